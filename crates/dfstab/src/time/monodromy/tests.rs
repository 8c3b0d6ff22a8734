//! Tests of the exact monodromy: against finite differences, closed forms and the capacity.

use super::{check_return_jacobian, expm, magnus6, return_jacobian_in, Mat, Rec};
use crate::feedback::Loop;
use crate::nonlinearity::Element;
use crate::ode::Tolerances;
use crate::poly::Poly;
use crate::statics::StaticNonlinearity;
use crate::tf::Tf;
use crate::time::element::{Model, Runner};
use crate::time::TimeLoop;
use nalgebra::DMatrix;

/// The capacity of the monodromy's matrices does not change a bit of the result: the
/// paper's engine loop (5 active coordinates in a capacity-8 state, 10 s with stop events at
/// `beta_l = 45`) and a 3-state saturation loop, at matrix capacities 5, 6 and 8; and
/// [`check_return_jacobian`] agrees with the full pass on success and on an error.
#[test]
fn matrix_capacity_leaves_every_bit() {
    fn pieces<const N: usize>(model: &Model<N>, y0: [f64; N], t_end: f64) -> Vec<Rec<N>> {
        let mut r = Runner::new(model, 0.0, y0, Default::default()).unwrap();
        let mut recs = Vec::new();
        r.run(t_end, |seg| {
            recs.push(Rec {
                t0: seg.t0,
                t1: seg.t1,
                mode: seg.mode,
                step: *seg.step,
            });
            crate::hybrid::Control::Continue
        })
        .unwrap();
        recs
    }
    fn check<const N: usize>(lp: &TimeLoop, y0: &[f64]) {
        let model = Model::<N>::new(lp);
        let recs = pieces(&model, model.pack(y0), 10.0);
        assert!(recs.windows(2).any(|w| w[0].mode != w[1].mode), "no event");
        let last = recs.last().unwrap();
        let (t, end) = (last.t1, last.step.y1);
        let full = |t: f64, end: &[f64; N]| {
            return_jacobian_in::<N, 8>(&model, &recs, t, end, true).map(Option::unwrap)
        };
        let m8 = full(t, &end).unwrap();
        // The checks alone pass where the full pass does, and fail with its error where it
        // fails (at the equilibrium the flow is tangent to every section).
        assert_eq!(check_return_jacobian(&model, &recs, t, &end), Ok(()));
        let at_rest = [0.0; N];
        let err = full(t, &at_rest).unwrap_err();
        assert!(err.to_string().contains("tangent to the section"), "{err}");
        assert_eq!(check_return_jacobian(&model, &recs, t, &at_rest), Err(err));
        for m in [
            return_jacobian_in::<N, 5>(&model, &recs, t, &end, true).unwrap(),
            return_jacobian_in::<N, 6>(&model, &recs, t, &end, true).unwrap(),
        ] {
            let m = m.unwrap();
            assert_eq!(m.shape(), m8.shape());
            for (a, b) in m.iter().zip(m8.iter()) {
                assert_eq!(a.to_bits(), b.to_bits(), "{a:e} vs {b:e}");
            }
        }
        assert!(m8.iter().all(|x| x.is_finite()) && m8.norm() > 0.0);
    }
    let vehicle = crate::vehicle::Vehicle::max_q();
    let paper = Loop::lester(&vehicle, 20.0, 35.0, 0.4, 2.0, 45.0)
        .unwrap()
        .time_loop()
        .unwrap();
    assert_eq!(paper.order() + paper.element_states(), 5);
    // The engine just short of the 45-degree stop and swinging onto it.
    check::<8>(&paper, &[0.0, 0.0, 0.0, 0.78, 1.0]);
    let tf = Tf::new(Poly::new(vec![10.0]), Poly::new(vec![0.0, 2.0, 3.0, 1.0])).unwrap();
    let sat = Element::Static {
        element: StaticNonlinearity::Saturation {
            slope: 1.0,
            breakpoint: 1.0,
        },
    };
    let sat = Loop::siso(&tf, sat, "k", 1.0).unwrap().time_loop().unwrap();
    check::<8>(&sat, &[3.0, 0.0, 0.0]);
}

/// The matrix exponential by scaling and squaring of a Taylor polynomial of degree 16
/// (`|A| / 2^s <= 1/2`: truncation below `1e-19` relative): the slow, obvious form that
/// [`expm`] replaced, kept as its oracle.
pub(super) fn expm_taylor(a: &DMatrix<f64>) -> DMatrix<f64> {
    let k = a.nrows();
    let norm = a.iter().fold(0.0f64, |m, x| m.max(x.abs())) * k as f64;
    let mut s = 0i32;
    if norm > 0.5 {
        s = (norm / 0.5).log2().ceil() as i32;
    }
    let a = a / 2f64.powi(s);
    // Horner: I + A (I + A/2 (I + A/3 (...))).
    let mut p = DMatrix::identity(k, k);
    for j in (1..=16).rev() {
        p = DMatrix::identity(k, k) + (&a * p) / j as f64;
    }
    for _ in 0..s {
        p = &p * &p;
    }
    p
}

fn mat<const N: usize>(a: &DMatrix<f64>) -> Mat<N> {
    let mut m = Mat::zeros(a.nrows());
    for i in 0..a.nrows() {
        for j in 0..a.ncols() {
            m.set(i, j, a[(i, j)]);
        }
    }
    m
}

/// The exponential of a rotation generator is the rotation (checks the scaling and squaring).
#[test]
fn expm_of_a_rotation() {
    let w = 7.3;
    let a = DMatrix::from_row_slice(2, 2, &[0.0, w, -w, 0.0]);
    let e = expm(&mat::<8>(&a)).to_dmatrix();
    let r = DMatrix::from_row_slice(2, 2, &[w.cos(), w.sin(), -w.sin(), w.cos()]);
    assert!((e - r).amax() < 1e-13);
}

/// The Padé exponential against the Taylor oracle on random 5 x 5 and 14 x 14 matrices whose
/// 1-norms span every degree (3, 5, 7, 9, 13) and the scaling (up to 80): agreement to 1e-13
/// relative to the largest entry of the exponential. The padding of the capacity stays zero.
#[test]
fn pade_expm_matches_taylor() {
    let mut next = crate::ode::uniform_sequence(0x9e37_79b9_7f4a_7c15);
    let mut worst = 0.0f64;
    for (k, target) in [5usize, 14]
        .iter()
        .flat_map(|&k| [1e-3, 1e-2, 0.2, 0.8, 2.0, 5.0, 20.0, 80.0].map(|t| (k, t)))
    {
        let a = DMatrix::from_fn(k, k, |_, _| next());
        let n1 = a.column_iter().map(|c| c.abs().sum()).fold(0.0, f64::max);
        let a = a * (target / n1);
        let want = expm_taylor(&a);
        let got = expm(&mat::<16>(&a));
        let err = (got.to_dmatrix() - &want).amax() / want.amax();
        worst = worst.max(err);
        assert!(err < 1e-13, "k {k}, norm {target}: {err:e}");
        for j in 0..16 {
            for i in 0..16 {
                if i >= k || j >= k {
                    assert_eq!(got.get(i, j), 0.0);
                }
            }
        }
    }
    eprintln!("Padé vs Taylor expm: worst relative difference {worst:.2e}");
}

/// The sixth-order Magnus step on `Phi' = J(t) Phi` with a smooth, non-commuting `J(t)`
/// against a tight DOP853 integration of the same equation: halving the step divides the
/// error by about `2^6` (order six), and 20 steps over one unit of time are accurate to 1e-9.
#[test]
fn magnus6_is_of_order_six() {
    fn jm(t: f64) -> DMatrix<f64> {
        DMatrix::from_row_slice(
            3,
            3,
            &[
                -0.3,
                1.0 + 0.5 * (2.0 * t).sin(),
                0.2,
                -1.0,
                -0.1 * t.cos(),
                0.7 * (3.0 * t).cos(),
                0.4 * t.sin(),
                0.0,
                -0.5 + 0.3 * (1.5 * t).cos(),
            ],
        )
    }
    struct Var;
    impl crate::ode::OdeSystem<9> for Var {
        fn rhs(&self, t: f64, y: &[f64; 9]) -> [f64; 9] {
            let phi = DMatrix::from_column_slice(3, 3, y);
            let d = jm(t) * phi;
            std::array::from_fn(|i| d[i])
        }
    }
    let mut id = [0.0; 9];
    for i in 0..3 {
        id[4 * i] = 1.0;
    }
    let settings = crate::ode::OdeSettings {
        tolerances: Tolerances::new(1e-14, 1e-16),
        ..crate::ode::OdeSettings::default()
    };
    let mut ode = crate::ode::Dop853::new(&Var, 0.0, id, settings).unwrap();
    while ode.t() < 1.0 {
        ode.step(&Var, 1.0).unwrap();
    }
    let want = DMatrix::from_column_slice(3, 3, ode.y());
    let err = |n: usize| {
        let h = 1.0 / n as f64;
        let mut phi = Mat::<4>::identity(3);
        for q in 0..n {
            let t0 = q as f64 * h;
            let om = magnus6(h, |c| mat::<4>(&jm(t0 + c * h)));
            phi = expm(&om).mul(&phi);
        }
        (phi.to_dmatrix() - &want).amax()
    };
    let (e10, e20) = (err(10), err(20));
    let ratio = e10 / e20;
    eprintln!("Magnus 6: error {e10:.2e} (10 steps), {e20:.2e} (20 steps), ratio {ratio:.1}");
    assert!(e20 < 1e-9, "{e20:e}");
    assert!((48.0..80.0).contains(&ratio), "order ratio {ratio}");
}

/// The stack solve against nalgebra's LU.
#[test]
fn stack_solve_matches_lu() {
    let a = DMatrix::from_fn(6, 6, |i, j| {
        ((i * 7 + j * 3) % 11) as f64 - 5.0 + 0.1 * j as f64
    });
    let b = DMatrix::from_fn(6, 6, |i, j| (i as f64 - j as f64).sin());
    let want = a.clone().lu().solve(&b).unwrap();
    let got = mat::<8>(&a).solve(&mat::<8>(&b)).unwrap().to_dmatrix();
    assert!((got - want).amax() < 1e-12);
}
