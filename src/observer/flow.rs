//! The flow of the observers between impacts, shared by (11), (16), (19), (20) and (22).
//!
//! Per coordinate i the flows (11a), (16a), (19a), (20a), (22a) are the same linear system
//!
//! ```text
//! q̂̇ᵢ = v̂ᵢ + k₁ (qᵢ − q̂ᵢ)            k₁ = 2/ε (eqs. 11aa, 16aa, 19aa, 22aa; see ERRATA E8 for 20)
//! v̂̇ᵢ = aᵢ(q) + k₂ (qᵢ − q̂ᵢ)         k₂ = 1/ε², a(q) = −B⁻¹Kq + B⁻¹u from the measured q
//! ν̂̇ᵢ = k₂ (qᵢ − q̂ᵢ)                 (11ac, 19ac and 22ac as corrected by ERRATA E6, E7)
//! ```
//!
//! driven by the measured position q(t). Over an interval where q(t) is the output of a linear
//! generator ż = A_g z (a polynomial, or the plant's own flow), the observer and the generator
//! together are one linear system, so one matrix exponential gives the exact solution: this is the
//! exact flow for continuous-time measurements and, with a parabolic interpolant of the samples,
//! ricochet's `exact` sampled scheme (ERRATA E11). [`euler_step`] is the paper's Section V-A scheme.
//!
//! Air drag departs from the paper's linear flow (5a): a ball with v̇ = g − k‖v‖v ([`crate::drag`])
//! has no exact linear generator. The sampled scheme takes the acceleration constant over each
//! sample interval at its value for the interval's measured mean velocity (the chord), and drives
//! v̂ with it ([`SignalKind::DrivingParabola`]); the error dynamics are then the paper's, and ν̂
//! integrates the drag along the flight, so ν̂ → v(t_i⁺) still holds to the midpoint rule's error.

use nalgebra::{DMatrix, DVector};
use std::collections::HashMap;

/// The part of the plant the observer knows: a(q) = M q + a₀ (M = −B⁻¹K, a₀ = B⁻¹u) and B⁻¹,
/// and for a single ball the air drag −k‖v‖v (`drag_k`, 1/m; 0 for the paper's linear flow).
#[derive(Debug, Clone)]
pub struct ObserverModel {
    pub accel_matrix: DMatrix<f64>,
    pub accel_offset: DVector<f64>,
    pub inv_mass: DVector<f64>,
    pub drag_k: f64,
}

impl ObserverModel {
    /// A single point mass under a constant acceleration u/m (eq. 5a).
    pub fn point_mass(accel: [f64; 2]) -> Self {
        ObserverModel {
            accel_matrix: DMatrix::zeros(2, 2),
            accel_offset: DVector::from_column_slice(&accel),
            inv_mass: DVector::from_element(2, 1.0),
            drag_k: 0.0,
        }
    }

    /// A ball under a constant acceleration with air drag: v̇ = a₀ − k‖v‖v ([`crate::drag`]).
    pub fn point_mass_with_drag(accel: [f64; 2], drag_k: f64) -> Self {
        ObserverModel {
            drag_k,
            ..Self::point_mass(accel)
        }
    }

    /// The model of a linear plant (eq. 18a).
    pub fn from_plant(plant: &crate::hybrid::LinearPlant) -> Self {
        let (m, a0) = plant.accel_model();
        ObserverModel {
            accel_matrix: m,
            accel_offset: a0,
            inv_mass: plant.mass.map(|x| 1.0 / x),
            drag_k: 0.0,
        }
    }

    pub fn dim(&self) -> usize {
        self.accel_offset.len()
    }

    /// a(q) = M q + a₀.
    pub fn accel(&self, q: &DVector<f64>) -> DVector<f64> {
        &self.accel_matrix * q + &self.accel_offset
    }

    /// a(q, v) = M q + a₀ − k‖v‖v: the drag at velocity v added (nothing when k = 0).
    pub fn accel_with_drag(&self, q: &DVector<f64>, v: &DVector<f64>) -> DVector<f64> {
        let a = self.accel(q);
        if self.drag_k == 0.0 {
            a
        } else {
            a - v * (self.drag_k * v.norm())
        }
    }
}

/// The observer's continuous state (q̂, v̂, ν̂).
#[derive(Debug, Clone, PartialEq)]
pub struct FlowState {
    pub q_hat: DVector<f64>,
    pub v_hat: DVector<f64>,
    pub nu_hat: DVector<f64>,
}

/// The gains k₁ = c/ε and k₂ = 1/ε².
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Gains {
    pub k1: f64,
    pub k2: f64,
}

impl Gains {
    /// k₁ = position_gain/ε (2 in eqs. 11, 16, 19, 22), k₂ = 1/ε².
    pub fn new(eps: f64, position_gain: f64) -> Self {
        Gains {
            k1: position_gain / eps,
            k2: 1.0 / (eps * eps),
        }
    }
}

/// Which family a measurement generator belongs to; generators of one family share A_g and the
/// output maps, so the transition matrix depends only on the interval's length.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum SignalKind {
    /// q(s) = p + ṗ s + p̈ s²/2 per coordinate: z = [p; ṗ; p̈; 1].
    Parabola,
    /// The same parabola, whose curvature p̈ is also the acceleration the observer integrates
    /// (instead of the model's a(q)): a flow with drag, whose acceleration is taken constant over
    /// each sample interval at its value for the interval's mean velocity.
    DrivingParabola,
    /// The plant's own flow: z = [q; v; 1], ż = A z.
    Plant,
}

/// A measured position signal over one interval, as the output q(s) = C_q z(s) of ż = A_g z.
#[derive(Debug, Clone)]
pub struct Signal {
    pub kind: SignalKind,
    pub generator: DMatrix<f64>,
    pub z0: DVector<f64>,
    /// Rows of z that hold q (the output map is a selection: q = z[q_rows]).
    pub q_offset: usize,
    /// Index of the constant state (z[one] = 1).
    pub one: usize,
}

impl Signal {
    /// The parabola q(s) = q0 + slope s + curvature s²/2 per coordinate.
    pub fn parabola(q0: &DVector<f64>, slope: &DVector<f64>, curvature: &DVector<f64>) -> Self {
        let d = q0.len();
        let g = 3 * d + 1;
        let mut a = DMatrix::zeros(g, g);
        for i in 0..d {
            a[(i, d + i)] = 1.0;
            a[(d + i, 2 * d + i)] = 1.0;
        }
        let mut z0 = DVector::zeros(g);
        z0.rows_mut(0, d).copy_from(q0);
        z0.rows_mut(d, d).copy_from(slope);
        z0.rows_mut(2 * d, d).copy_from(curvature);
        z0[3 * d] = 1.0;
        Signal {
            kind: SignalKind::Parabola,
            generator: a,
            z0,
            q_offset: 0,
            one: 3 * d,
        }
    }

    /// [`Signal::parabola`] whose curvature drives the observer's velocity (SignalKind::DrivingParabola).
    pub fn driving_parabola(
        q0: &DVector<f64>,
        slope: &DVector<f64>,
        curvature: &DVector<f64>,
    ) -> Self {
        Signal {
            kind: SignalKind::DrivingParabola,
            ..Self::parabola(q0, slope, curvature)
        }
    }

    /// The plant's exact flow from state (q, v): continuous-time measurements q(t).
    pub fn plant_flow(plant: &crate::hybrid::LinearPlant, x: &crate::hybrid::State) -> Self {
        let d = plant.dim();
        let mut z0 = DVector::zeros(2 * d + 1);
        z0.rows_mut(0, d).copy_from(&x.q);
        z0.rows_mut(d, d).copy_from(&x.v);
        z0[2 * d] = 1.0;
        Signal {
            kind: SignalKind::Plant,
            generator: plant.augmented_flow_matrix(),
            z0,
            q_offset: 0,
            one: 2 * d,
        }
    }
}

/// Exact flow of the observer driven by a [`Signal`], with a cache of transition matrices.
#[derive(Debug, Default, Clone)]
pub struct ExactFlow {
    cache: HashMap<(SignalKind, u64), DMatrix<f64>>,
    /// Per family, an interval whose transition matrix is known, with the joint matrix J:
    /// another interval's is then that one's times exp(J·δ), δ the small difference (the
    /// frames of a rolling-shutter clip are each retimed a little, so that no two intervals
    /// are alike, and a full exponential for each was a tenth of an analysis).
    bases: HashMap<SignalKind, Base>,
}

/// An interval (s), the joint matrix J, its ∞-norm and exp(J·interval).
#[derive(Debug, Clone)]
struct Base {
    dt: f64,
    joint: DMatrix<f64>,
    joint_norm: f64,
    phi: DMatrix<f64>,
}

/// Cached transition matrices beyond this count are dropped (variable frame rates make many).
const CACHE_LIMIT: usize = 256;

impl ExactFlow {
    /// The joint matrix of d/dt [z; q̂; v̂; ν̂].
    fn joint_matrix(model: &ObserverModel, gains: Gains, sig: &Signal) -> DMatrix<f64> {
        let d = model.dim();
        let g = sig.z0.len();
        let n = g + 3 * d;
        let mut j = DMatrix::zeros(n, n);
        j.view_mut((0, 0), (g, g)).copy_from(&sig.generator);
        let (iq, iv, inu) = (g, g + d, g + 2 * d);
        for i in 0..d {
            let zq = sig.q_offset + i;
            // q̂̇ = v̂ + k₁(q − q̂)
            j[(iq + i, iv + i)] = 1.0;
            j[(iq + i, iq + i)] = -gains.k1;
            j[(iq + i, zq)] += gains.k1;
            // v̂̇ = M q + a₀ + k₂(q − q̂), or p̈ + k₂(q − q̂) for a driving parabola
            j[(iv + i, iq + i)] = -gains.k2;
            j[(iv + i, zq)] += gains.k2;
            if sig.kind == SignalKind::DrivingParabola {
                j[(iv + i, 2 * d + i)] += 1.0;
            } else {
                for k in 0..d {
                    j[(iv + i, sig.q_offset + k)] += model.accel_matrix[(i, k)];
                }
                j[(iv + i, sig.one)] += model.accel_offset[i];
            }
            // ν̂̇ = k₂(q − q̂)
            j[(inu + i, iq + i)] = -gains.k2;
            j[(inu + i, zq)] += gains.k2;
        }
        j
    }

    /// Advances `x` by `dt` seconds along the measured signal `sig`, exactly.
    pub fn advance(
        &mut self,
        model: &ObserverModel,
        gains: Gains,
        x: &mut FlowState,
        sig: &Signal,
        dt: f64,
    ) {
        if dt <= 0.0 {
            return;
        }
        let d = model.dim();
        let key = (sig.kind, dt.to_bits());
        if self.cache.len() > CACHE_LIMIT {
            self.cache.clear();
        }
        let bases = &mut self.bases;
        let phi = self
            .cache
            .entry(key)
            .or_insert_with(|| match bases.get(&sig.kind) {
                Some(b) if b.joint_norm * (dt - b.dt).abs() <= SMALL_NORM => {
                    &b.phi * exp_small(&(&b.joint * (dt - b.dt)))
                }
                Some(b) => (&b.joint * dt).exp(),
                None => {
                    let joint = Self::joint_matrix(model, gains, sig);
                    let phi = (&joint * dt).exp();
                    let base = Base {
                        dt,
                        joint_norm: norm_inf(&joint),
                        joint,
                        phi: phi.clone(),
                    };
                    bases.insert(sig.kind, base);
                    phi
                }
            });
        let g = sig.z0.len();
        let mut y = DVector::zeros(g + 3 * d);
        y.rows_mut(0, g).copy_from(&sig.z0);
        y.rows_mut(g, d).copy_from(&x.q_hat);
        y.rows_mut(g + d, d).copy_from(&x.v_hat);
        y.rows_mut(g + 2 * d, d).copy_from(&x.nu_hat);
        let y = &*phi * y;
        x.q_hat.copy_from(&y.rows(g, d));
        x.v_hat.copy_from(&y.rows(g + d, d));
        x.nu_hat.copy_from(&y.rows(g + 2 * d, d));
    }
}

/// The largest ‖J·δ‖∞ for which exp(J·dt) is found from a known exp(J·dt₀) (δ = dt − dt₀):
/// exp(J·δ) is then within a tenth of the identity, so that the product loses nothing to
/// cancellation however stiff J is. A larger step gets its own exponential.
const SMALL_NORM: f64 = 0.1;

fn norm_inf(a: &DMatrix<f64>) -> f64 {
    a.row_iter()
        .map(|r| r.iter().map(|x| x.abs()).sum::<f64>())
        .fold(0.0, f64::max)
}

/// exp(A) for ‖A‖∞ ≤ [`SMALL_NORM`]: its Taylor series to double precision (the k-th term is
/// under 0.1^k/k!, below 10⁻¹⁸ from k = 12).
fn exp_small(a: &DMatrix<f64>) -> DMatrix<f64> {
    let n = a.nrows();
    let mut sum = DMatrix::identity(n, n);
    let mut term = DMatrix::identity(n, n);
    for k in 1..=14 {
        term = &term * a / k as f64;
        sum += &term;
        if term.amax() < 1e-18 {
            break;
        }
    }
    sum
}

/// One forward-Euler step of length dt with the measurement q held from the start of the step:
/// the paper's Section V-A scheme (ERRATA E11: stable for 0 < dt·k₁/2 < 2 with k₁ = 2/ε). With
/// drag, the drag is that of the estimated velocity v̂ (the one velocity this scheme has).
pub fn euler_step(
    model: &ObserverModel,
    gains: Gains,
    x: &mut FlowState,
    q: &DVector<f64>,
    dt: f64,
) {
    let q_tilde = q - &x.q_hat;
    let a = model.accel_with_drag(q, &x.v_hat);
    let dq = (&x.v_hat + &q_tilde * gains.k1) * dt;
    let dv = (a + &q_tilde * gains.k2) * dt;
    let dnu = &q_tilde * (gains.k2 * dt);
    x.q_hat += dq;
    x.v_hat += dv;
    x.nu_hat += dnu;
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A matrix like the observer's joint matrix: entries of very different sizes.
    fn joint_like(seed: u64, n: usize) -> DMatrix<f64> {
        let mut s = seed;
        DMatrix::from_fn(n, n, |i, j| {
            s = s
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            let u = (s >> 11) as f64 / (1u64 << 53) as f64 - 0.5;
            u * if (i + j) % 3 == 0 { 800.0 } else { 40.0 }
        })
    }

    #[test]
    fn the_small_exponential_is_the_exponential() {
        for (seed, delta) in [(1, 1e-9), (2, 1e-7), (3, 1e-6), (4, 1e-5), (5, 2e-5)] {
            let a = joint_like(seed, 11) * delta;
            assert!(norm_inf(&a) <= SMALL_NORM, "{}", norm_inf(&a));
            let (ours, theirs) = (exp_small(&a), a.exp());
            let err = (&ours - &theirs).amax() / theirs.amax();
            assert!(err < 1e-13, "δ = {delta}: relative error {err:e}");
        }
    }

    #[test]
    fn an_interval_near_a_known_one_is_advanced_as_a_fresh_exponential_would() {
        let d = 2;
        let z0 = DVector::from_vec(vec![0.1, 0.7, 1.2, 2.0, 0.0, -9.81, 1.0]);
        let sig = Signal::parabola(
            &z0.rows(0, d).into(),
            &z0.rows(d, d).into(),
            &z0.rows(2 * d, d).into(),
        );
        let model = ObserverModel::point_mass([0.0, -9.81]);
        let gains = Gains::new(0.05, 2.0);
        let start = FlowState {
            q_hat: DVector::from_vec(vec![0.0, 0.5]),
            v_hat: DVector::from_vec(vec![1.0, 2.5]),
            nu_hat: DVector::zeros(d),
        };
        let mut warm = ExactFlow::default();
        let mut x = start.clone();
        warm.advance(&model, gains, &mut x, &sig, 1.0 / 240.0);
        for dt in [1.0 / 240.0 + 3e-5, 1.0 / 240.0 - 2e-4, 1.0 / 60.0] {
            let (mut a, mut b) = (start.clone(), start.clone());
            warm.advance(&model, gains, &mut a, &sig, dt);
            ExactFlow::default().advance(&model, gains, &mut b, &sig, dt);
            let gap = (&a.v_hat - &b.v_hat).amax() + (&a.q_hat - &b.q_hat).amax();
            assert!(gap < 1e-12, "dt = {dt}: {gap:e}");
        }
    }
}
