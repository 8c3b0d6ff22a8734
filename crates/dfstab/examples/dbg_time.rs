use dfstab::lti::StateSpace;
use dfstab::nonlinearity::Element;
use dfstab::poly::Poly;
use dfstab::statics::StaticNonlinearity;
use dfstab::tf::Tf;
use dfstab::time::sim::{simulate, TimeSimSettings};
use dfstab::time::TimeLoop;
fn main() {
    let l = Tf::new(Poly::new(vec![10.0]), Poly::new(vec![0.0, 2.0, 3.0, 1.0])).unwrap();
    let lp = TimeLoop::new(StateSpace::from_tf(&l).unwrap(), Element::Static { element: StaticNonlinearity::Sine }).unwrap();
    let run = simulate(&lp, &[0.2, 0.0, 0.0], 100.0, &TimeSimSettings::default()).unwrap();
    for c in run.crossings.iter().rev().take(6) { println!("{} {:?} e={}", c.t, c.state, lp.error_signal(&c.state)); }
}
