//! The launch-vehicle builder: inactive parts reproduce the rigid loop exactly, the exact crossing
//! gains put closed-loop eigenvalues (computed independently, from the physical state matrix) on
//! the imaginary axis, the two routes (polynomial algebra and physical state space) agree, and bad
//! input is rejected with the field named.
#![allow(clippy::float_cmp)] // exact values are intended: inert parts must reproduce the bits

#[path = "common/closed_loop.rs"]
mod closed_loop;
use closed_loop::closed_loop_matrix;
use dfstab::error::Error;
use dfstab::linear::{
    engine_tf, is_hurwitz, stable_gain_intervals, stable_set, Crossing, Interval, LoopParams,
};
use dfstab::lti::{eigenvalues, AffineTf};
use dfstab::plant::{
    example_12th_order, BendingMode, Filter, MassProperties, SloshMode, VehicleLoop,
};
use dfstab::vehicle::Vehicle;
use num_complex::Complex64;

fn rigid() -> VehicleLoop {
    VehicleLoop::rigid(Vehicle::max_q())
}

/// A realistic upper-stage tank: 8 % of the mass, 300 in forward of the c.g., 2.5 rad/s.
fn slosh_mass() -> MassProperties {
    MassProperties {
        gyration_radius: 600.0,
        axial_acceleration: 600.0,
    }
}

fn with_slosh(mut l: VehicleLoop, mass_ratio: f64, frequency: f64) -> VehicleLoop {
    l.slosh.push(SloshMode {
        mass_ratio,
        station: 300.0,
        frequency,
        damping: 0.02,
    });
    l.mass = Some(slosh_mass());
    l
}

/// The three inert parts: each adds a factor common to numerator and denominator of `L`.
fn inert_variants() -> Vec<(&'static str, VehicleLoop)> {
    let mut bend = rigid();
    bend.bending.push(BendingMode::new(8.0, 0.01, 0.0, 0.02));
    let slosh = with_slosh(rigid(), 0.0, 2.5);
    let mut filt = rigid();
    filt.filters
        .push(Filter::new(vec![0.1, 1.0], vec![0.1, 1.0]));
    let mut all = with_slosh(rigid(), 0.0, 2.5);
    all.bending.push(BendingMode::new(8.0, 0.01, 0.0, 0.02));
    all.bending.push(BendingMode {
        frequency: 19.0,
        damping: 0.005,
        gain: 0.7,
        slope_attitude: 0.0,
        slope_rate: 0.0,
    });
    all.filters
        .push(Filter::new(vec![1.0, 3.0, 400.0], vec![1.0, 3.0, 400.0]));
    vec![
        ("bending mode with zero gain", bend),
        ("slosh mode with zero mass", slosh),
        ("identity filter", filt),
        ("all of them", all),
    ]
}

fn grid() -> Vec<LoopParams> {
    let mut v = Vec::new();
    for xi in [0.2, 0.4, 0.7] {
        for wn in [1.0, 2.0, 3.0, 5.0, 8.0] {
            for a0 in [2.0, 10.0, 20.0, 40.0, 80.0] {
                v.push(LoopParams::new(xi, wn, a0).unwrap());
            }
        }
    }
    v
}

fn rel(a: f64, b: f64) -> f64 {
    if a == b {
        0.0
    } else {
        (a - b).abs() / b.abs()
    }
}

/// The linear part of the rigid vehicle loop is the paper's `(a0 + a1 s) A/C`; through
/// `AffineTf::char_poly_parts` its crossings equal those of `linear::stable_set` to 1e-12 relative
/// (not bit for bit: the products `P0 = D_E C + wn^2 (a0 A)` are rounded in another order than in
/// `linear::char_poly_parts`).
#[test]
fn rigid_loop_matches_linear_stable_set() {
    let l = rigid();
    let plant = Vehicle::max_q().plant().unwrap();
    let mut worst = 0.0f64;
    let mut count = 0;
    for p in grid() {
        let want = stable_set(&plant, &p);
        let lp = l.linear_part(p.a0).unwrap();
        let (p0, p1) = lp.char_poly_parts(&engine_tf(p.xi, p.wn));
        let (iv, cr) = stable_gain_intervals(&p0, &p1);
        assert_eq!(cr.len(), want.crossings.len(), "{p:?}");
        assert_eq!(iv.len(), want.stable_a1.len(), "{p:?}");
        for (a, b) in cr.iter().zip(&want.crossings) {
            worst = worst.max(rel(a.a1, b.a1)).max(rel(a.w, b.w));
            count += 1;
        }
        for (a, b) in iv.iter().zip(&want.stable_a1) {
            worst = worst.max(rel(a.lo, b.lo));
            assert_eq!(a.hi.is_some(), b.hi.is_some());
            if let (Some(x), Some(y)) = (a.hi, b.hi) {
                worst = worst.max(rel(x, y));
            }
        }
    }
    println!("rigid vs linear::stable_set: {count} crossings, worst relative difference {worst:e}");
    assert!(count > 50);
    assert!(worst <= 1e-12, "worst relative difference {worst:e}");
}

/// A bending mode with zero gain, a slosh mode with zero mass and an identity filter cancel
/// exactly (their factor is left out of the polynomial algebra): the linear part, the stable
/// intervals and the crossings are bit for bit those of the rigid loop. The state-space route keeps
/// the inert states, and its transfer function still equals the rigid one to 1e-12.
#[test]
fn inert_parts_reproduce_the_rigid_results_exactly() {
    let base = rigid();
    for (what, l) in inert_variants() {
        assert!(l.order() > base.order(), "{what}: the states are kept");
        for p in grid() {
            let a = base.linear_part(p.a0).unwrap();
            let b = l.linear_part(p.a0).unwrap();
            assert_eq!(a, b, "{what}: linear part at a0 = {}", p.a0);
            let lin = engine_tf(p.xi, p.wn);
            let (ra, ca) =
                stable_gain_intervals(&a.char_poly_parts(&lin).0, &a.char_poly_parts(&lin).1);
            let (rb, cb) =
                stable_gain_intervals(&b.char_poly_parts(&lin).0, &b.char_poly_parts(&lin).1);
            assert_eq!(ra, rb, "{what}: {p:?}");
            assert_eq!(ca, cb, "{what}: {p:?}");
        }
        let (a0, a1) = (20.0, 12.0);
        let ss = l.state_space(a0, a1).unwrap();
        let rigid_l = base.linear_part(a0).unwrap();
        for s in [
            Complex64::new(0.0, 0.5),
            Complex64::new(-0.2, 3.0),
            Complex64::new(0.1, 8.0),
        ] {
            let x = ss.eval_c(s).unwrap();
            let y = rigid_l.eval_c(a1, s);
            assert!(
                (x - y).norm() <= 1e-12 * y.norm(),
                "{what} at {s}: {x} vs {y}"
            );
        }
    }
}

/// Loops with real bending modes and filters: the 12th-order example, the same with a slosh mode,
/// and a harder one (no bending low-pass, a lead filter, stronger modes) whose crossings are at all
/// three modes.
fn flexible_loops() -> Vec<(&'static str, VehicleLoop)> {
    let mut hard = example_12th_order();
    hard.filters = vec![Filter::new(vec![0.5, 1.0], vec![0.05, 1.0])];
    for m in hard.bending.iter_mut() {
        m.gain *= 4.0;
    }
    vec![
        ("12th order", example_12th_order()),
        (
            "12th order + slosh",
            with_slosh(example_12th_order(), 0.08, 2.5),
        ),
        ("three modes, lead filter", hard),
    ]
}

fn engines() -> Vec<(f64, f64)> {
    vec![(0.4, 3.0), (0.7, 2.0), (0.2, 8.0), (0.5, 20.0), (0.3, 40.0)]
}

/// Every finite crossing gain `a1` of `stable_gain_intervals` makes the closed-loop state matrix
/// (built physically by blocks, eigenvalues by nalgebra) have an eigenvalue `+-jw` to 1e-9.
#[test]
fn crossings_put_a_closed_loop_eigenvalue_on_the_imaginary_axis() {
    let mut worst_re = 0.0f64;
    let mut worst_im = 0.0f64;
    let mut count = 0;
    let mut above_8 = 0;
    for (what, l) in flexible_loops() {
        for (xi, wn) in engines() {
            for a0 in [2.0, 10.0, 20.0, 40.0] {
                let lp = l.linear_part(a0).unwrap();
                let (p0, p1) = lp.char_poly_parts(&engine_tf(xi, wn));
                assert_eq!(
                    p0.degree(),
                    Some(l.order() + 2),
                    "{what}: P has the loop's order"
                );
                let (_, cr) = stable_gain_intervals(&p0, &p1);
                for c in cr.iter().filter(|c| c.w.is_finite()) {
                    let m = closed_loop_matrix(&l.state_space(a0, c.a1).unwrap(), xi, wn);
                    let ev = eigenvalues(&m).unwrap();
                    let target = Complex64::new(0.0, c.w);
                    let best = ev
                        .iter()
                        .min_by(|x, y| (*x - target).norm().total_cmp(&(*y - target).norm()))
                        .unwrap();
                    let scale = c.w.max(1.0);
                    let (dre, dim) = (best.re.abs() / scale, (best.im - c.w).abs() / scale);
                    assert!(
                        dre <= 1e-9 && dim <= 1e-9,
                        "{what} xi {xi} wn {wn} a0 {a0} a1 {}: eigenvalue {best} vs j{}",
                        c.a1,
                        c.w
                    );
                    worst_re = worst_re.max(dre);
                    worst_im = worst_im.max(dim);
                    count += 1;
                    if c.w > 8.5 {
                        above_8 += 1;
                    }
                }
            }
        }
    }
    println!(
        "{count} crossings ({above_8} above 8.5 rad/s): max |Re lambda|/max(w,1) = {worst_re:e}, max |Im lambda - w|/max(w,1) = {worst_im:e}"
    );
    assert!(
        count >= 100 && above_8 >= 10,
        "{count} crossings, {above_8} above 8.5 rad/s"
    );
}

fn inside(iv: &[Interval], x: f64) -> bool {
    iv.iter().any(|i| i.contains(x))
}

fn near_crossing(cr: &[Crossing], x: f64) -> bool {
    cr.iter().any(|c| (c.a1 - x).abs() <= 1e-6 * c.a1)
}

/// Between crossings, the Routh-Hurwitz verdict of `stable_gain_intervals` equals the eigenvalue
/// verdict of the closed-loop state matrix at sampled `a1` (log-spaced over six decades).
#[test]
fn hurwitz_verdicts_equal_eigenvalue_verdicts() {
    let mut stable_samples = 0;
    let mut unstable_samples = 0;
    for (what, l) in flexible_loops() {
        for (xi, wn) in engines() {
            for a0 in [2.0, 10.0, 40.0] {
                let lp = l.linear_part(a0).unwrap();
                let (p0, p1) = lp.char_poly_parts(&engine_tf(xi, wn));
                let (iv, cr) = stable_gain_intervals(&p0, &p1);
                let mut samples: Vec<f64> = (0..120)
                    .map(|i| 1e-2 * 10f64.powf(i as f64 / 20.0))
                    .collect();
                for w in cr.windows(2) {
                    samples.push(0.5 * (w[0].a1 + w[1].a1));
                }
                for a1 in samples.into_iter().filter(|&x| !near_crossing(&cr, x)) {
                    let ev =
                        eigenvalues(&closed_loop_matrix(&l.state_space(a0, a1).unwrap(), xi, wn))
                            .unwrap();
                    let by_eig = ev.iter().all(|z| z.re < 0.0);
                    let by_set = inside(&iv, a1);
                    assert_eq!(by_eig, by_set, "{what} xi {xi} wn {wn} a0 {a0} a1 {a1}");
                    assert_eq!(by_set, is_hurwitz(&(&p0 + &p1.scale(a1))));
                    if by_eig {
                        stable_samples += 1;
                    } else {
                        unstable_samples += 1;
                    }
                }
            }
        }
    }
    println!("verdicts: {stable_samples} stable and {unstable_samples} unstable samples agree");
    assert!(stable_samples > 100 && unstable_samples > 100);
}

/// The two routes: `C (sI - A)^-1 B` of the physical state space (LU solve per point) equals the
/// polynomial `L(s)` of `linear_part` to 1e-10 relative, and so does the state space's transfer
/// function by the Hessenberg route.
#[test]
fn state_space_agrees_with_linear_part() {
    let mut loops = flexible_loops();
    let mut two = with_slosh(example_12th_order(), 0.05, 1.8);
    two.slosh.push(SloshMode {
        mass_ratio: 0.03,
        station: -150.0,
        frequency: 3.4,
        damping: 0.0,
    });
    loops.push(("12th order + two slosh modes", two));
    let mut worst = 0.0f64;
    let mut worst_tf = 0.0f64;
    for (what, l) in &loops {
        for (a0, a1) in [(2.0, 1.0), (20.0, 12.0), (40.0, 0.3)] {
            let ss = l.state_space(a0, a1).unwrap();
            assert_eq!(ss.order(), l.order());
            assert_eq!(ss.d, 0.0);
            let lp = l.linear_part(a0).unwrap();
            let tf = ss.transfer_function();
            for s in [
                Complex64::new(0.0, 0.3),
                Complex64::new(0.0, 2.0),
                Complex64::new(-0.5, 7.9),
                Complex64::new(0.2, 19.0),
                Complex64::new(0.0, 33.1),
                Complex64::new(3.0, 0.0),
            ] {
                let y = lp.eval_c(a1, s);
                let x = ss.eval_c(s).unwrap();
                let e = (x - y).norm() / y.norm();
                worst = worst.max(e);
                assert!(e <= 1e-10, "{what} a0 {a0} a1 {a1} at {s}: {x} vs {y}");
                let e = (tf.eval_c(s) - y).norm() / y.norm();
                worst_tf = worst_tf.max(e);
                assert!(e <= 1e-10, "{what}: Hessenberg transfer function at {s}");
            }
        }
    }
    println!("state space vs linear part: {worst:e}; its transfer function: {worst_tf:e}");
}

/// Slosh physics: a very stiff slosh spring freezes the propellant (the rigid loop to O(1/w^2)),
/// a soft one does not; and with no external force the slosh mass only exchanges momentum with the
/// vehicle (normal momentum `v + sum mu xi'` and, at zero axial acceleration, pitch momentum
/// `theta' + sum mu l xi'/r^2` are constants of the motion of the state matrix).
#[test]
fn slosh_mode_freezes_when_stiff_and_conserves_momentum() {
    let (a0, a1) = (20.0, 12.0);
    let rigid_l = rigid().linear_part(a0).unwrap();
    let stiff = with_slosh(rigid(), 0.08, 1e4).linear_part(a0).unwrap();
    let soft = with_slosh(rigid(), 0.08, 2.5).linear_part(a0).unwrap();
    for w in [0.5, 1.0, 2.0, 5.0] {
        let s = Complex64::new(0.0, w);
        let r = rigid_l.eval_c(a1, s);
        assert!(
            (stiff.eval_c(a1, s) - r).norm() <= 1e-5 * r.norm(),
            "stiff at {w}"
        );
        assert!(
            (soft.eval_c(a1, s) - r).norm() >= 1e-3 * r.norm(),
            "soft at {w}"
        );
    }
    let mut free = Vehicle::max_q();
    free.normal_damping = 0.0;
    free.normal_attitude = 0.0;
    free.normal_attitude_rate = 0.0;
    free.pitch_normal_rate = 0.0;
    free.pitch_stiffness = 0.0;
    free.pitch_damping = 0.0;
    let mut l = with_slosh(VehicleLoop::rigid(free), 0.08, 2.5);
    l.slosh.push(SloshMode {
        mass_ratio: 0.05,
        station: -200.0,
        frequency: 3.1,
        damping: 0.01,
    });
    l.mass = Some(MassProperties {
        gyration_radius: 600.0,
        axial_acceleration: 0.0,
    });
    let ss = l.state_space(a0, a1).unwrap();
    let r2 = 600.0f64 * 600.0;
    let n = ss.order();
    for k in 0..n {
        let lin = ss.a[(0, k)] + 0.08 * ss.a[(4, k)] + 0.05 * ss.a[(6, k)];
        let ang = ss.a[(2, k)] + (0.08 * 300.0 * ss.a[(4, k)] - 0.05 * 200.0 * ss.a[(6, k)]) / r2;
        assert!(lin.abs() <= 1e-12, "normal momentum, column {k}: {lin:e}");
        assert!(ang.abs() <= 1e-12, "pitch momentum, column {k}: {ang:e}");
    }
}

#[test]
fn example_12th_order_is_twelfth_order_and_strictly_proper() {
    let l = example_12th_order();
    l.validate().unwrap();
    assert_eq!(l.order(), 12);
    let lp: AffineTf = l.linear_part(20.0).unwrap();
    assert_eq!(lp.d.degree(), Some(12));
    assert!(lp.n0.degree().unwrap_or(0) < 12 && lp.n1.degree().unwrap_or(0) < 12);
    assert_eq!(
        closed_loop_matrix(&l.state_space(20.0, 12.0).unwrap(), 0.4, 3.0).nrows(),
        14
    );
}

#[test]
fn loop_files_roundtrip_and_read_presets_and_slopes() {
    let l = with_slosh(example_12th_order(), 0.08, 2.5);
    let text = toml::to_string(&l).unwrap();
    assert_eq!(VehicleLoop::from_toml_str(&text).unwrap(), l);
    let text = r#"
        [vehicle]
        preset = "max-q"
        [[bending]]
        frequency = 8.0
        damping = 0.01
        gain = 0.5
        slope = 0.1
        [[bending]]
        frequency = 19.0
        damping = 0.005
        gain = 0.8
        slope_attitude = 0.02
        slope_rate = -0.03
        [[filters]]
        num = [324.0]
        den = [1.0, 18.0, 324.0]
    "#;
    let l = VehicleLoop::from_toml_str(text).unwrap();
    assert_eq!(l.vehicle, Vehicle::max_q());
    assert_eq!(l.bending[0].slope_attitude, 0.1);
    assert_eq!(l.bending[0].slope_rate, 0.1);
    assert_eq!(
        (l.bending[1].slope_attitude, l.bending[1].slope_rate),
        (0.02, -0.03)
    );
    assert_eq!(l.order(), 9);
}

fn field_of(e: Error) -> String {
    match e {
        Error::InvalidParameter { name, .. } => name,
        other => panic!("expected InvalidParameter, got {other:?}"),
    }
}

/// Bad values: each is an `InvalidParameter` naming the field, from `validate` and from every
/// entry point (no panics).
#[test]
fn bad_input_is_rejected_with_the_field_named() {
    type Edit = Box<dyn Fn(&mut VehicleLoop)>;
    let cases: Vec<(&str, Edit)> = vec![
        (
            "bending[1].frequency",
            Box::new(|l| l.bending[1].frequency = -19.0),
        ),
        (
            "bending[0].damping",
            Box::new(|l| l.bending[0].damping = f64::NAN),
        ),
        (
            "bending[2].gain",
            Box::new(|l| l.bending[2].gain = f64::INFINITY),
        ),
        (
            "bending[0].slope_rate",
            Box::new(|l| l.bending[0].slope_rate = f64::NAN),
        ),
        (
            "filters[1].num",
            Box::new(|l| l.filters[1] = Filter::new(vec![1.0, 0.0, 0.0], vec![1.0, 50.0])),
        ),
        (
            "filters[0].den[0]",
            Box::new(|l| l.filters[0] = Filter::new(vec![324.0], vec![0.0, 18.0, 324.0])),
        ),
        (
            "filters[0].num[0]",
            Box::new(|l| l.filters[0].num[0] = f64::NAN),
        ),
        ("filters[1].den", Box::new(|l| l.filters[1].den.clear())),
        ("filters[1].num", Box::new(|l| l.filters[1].num = vec![0.0])),
        (
            "slosh[0].mass_ratio",
            Box::new(|l| *l = with_slosh(l.clone(), 1.5, 2.5)),
        ),
        (
            "slosh[0].frequency",
            Box::new(|l| *l = with_slosh(l.clone(), 0.05, -1.0)),
        ),
        (
            "mass",
            Box::new(|l| {
                *l = with_slosh(l.clone(), 0.05, 2.5);
                l.mass = None;
            }),
        ),
        (
            "mass.gyration_radius",
            Box::new(|l| {
                *l = with_slosh(l.clone(), 0.05, 2.5);
                l.mass = Some(MassProperties {
                    gyration_radius: 0.0,
                    axial_acceleration: 600.0,
                });
            }),
        ),
        // 60 % of the mass 300 in forward of the c.g. of a vehicle with r = 600 in: no inertia left.
        (
            "slosh",
            Box::new(|l| {
                *l = with_slosh(l.clone(), 0.6, 2.5);
                l.mass = Some(MassProperties {
                    gyration_radius: 200.0,
                    axial_acceleration: 600.0,
                });
            }),
        ),
    ];
    for (field, edit) in cases {
        let mut l = example_12th_order();
        edit(&mut l);
        assert_eq!(field_of(l.validate().unwrap_err()), field);
        assert_eq!(field_of(l.linear_part(20.0).unwrap_err()), field);
        assert_eq!(field_of(l.state_space(20.0, 12.0).unwrap_err()), field);
    }
    let l = example_12th_order();
    assert_eq!(field_of(l.linear_part(f64::NAN).unwrap_err()), "a0");
    assert_eq!(field_of(l.state_space(20.0, f64::NAN).unwrap_err()), "a1");
    let mut bad = l.clone();
    bad.vehicle.control_moment = f64::NAN;
    assert!(matches!(bad.validate(), Err(Error::Vehicle(_))));
}

/// Bad files: one message naming the key (and the line, from the TOML parser).
#[test]
fn bad_loop_files_name_the_key() {
    let ok = "[vehicle]\npreset = \"max-q\"\n";
    assert!(VehicleLoop::from_toml_str(ok).is_ok());
    let cases = [
        ("[vehicle]\npreset = \"max-q\"\n[[bending]]\nfrequency = 8.0\ndamping = 0.01\ngain = 0.5\nslope = 0.1\nslop = 2.0\n", "slop"),
        ("[vehicle]\npreset = \"max-q\"\n[[bending]]\nfrequency = 8.0\ndamping = 0.01\ngain = 0.5\n", "slope"),
        ("[vehicle]\npreset = \"max-q\"\n[[bending]]\nfrequency = 8.0\ndamping = 0.01\ngain = 0.5\nslope = 0.1\nslope_rate = 0.2\n", "slope"),
        ("[vehicle]\npreset = \"max-q\"\n[[bending]]\nfrequency = \"fast\"\ndamping = 0.01\ngain = 0.5\nslope = 0.1\n", "frequency"),
        ("[vehicle]\npreset = \"max-q\"\n[[bending]]\nfrequency = -8.0\ndamping = 0.01\ngain = 0.5\nslope = 0.1\n", "bending[0].frequency"),
        ("[vehicle]\npreset = \"max-q\"\n[[filters]]\nnum = [1.0, 2.0, 3.0]\nden = [1.0, 2.0]\n", "filters[0].num"),
        ("[vehicle]\npreset = \"max-q\"\n[[filters]]\nnum = [1.0]\nden = [1.0, nan]\n", "filters[0].den[1]"),
        ("[vehicle]\npreset = \"min-q\"\n", "preset"),
        ("[vehicle]\npreset = \"max-q\"\ncontrol_force = 1.0\n", "control_force"),
        ("[vehicle]\nnormal_damping = 0.0\n", "normal_attitude"),
        ("[vehicle]\npreset = \"max-q\"\n[autopilot]\na0 = 1.0\n", "autopilot"),
        ("bending = []\n", "vehicle"),
    ];
    for (text, key) in cases {
        let msg = VehicleLoop::from_toml_str(text).unwrap_err().to_string();
        assert!(msg.contains(key), "{key:?} not in {msg:?}");
        assert!(!msg.contains('\n') || msg.contains("line"), "{msg:?}");
    }
}
