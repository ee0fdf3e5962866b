//! Ballistic arcs of a track (pure): between impacts the ball flies under gravity alone, so each
//! flight is a parabola with a known acceleration — or, for a light ball, the flight with air
//! drag of [`crate::drag`] (q̈ = g − k‖q̇‖q̇), fitted by Gauss–Newton from the parabola. Fitting one on each side of a time tells
//! whether the ball's velocity jumped there (an impact) and where the two arcs meet (the impact
//! time, to a fraction of a frame); this is how the track checks the audio's impacts and finds
//! impacts itself when there is no sound.
//!
//! Coordinates are the world's (m, q₁ right, q₂ up) but nothing here depends on it.

use crate::drag::{acceleration, fly, fly_each_to_each, fly_to_each};

/// One measured position.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Point {
    pub t: f64,
    pub q: [f64; 2],
}

/// A least-squares arc q(t) = p + v (t − t_ref) + ½ a (t − t_ref)² with a known a, or with drag
/// (`drag_k` > 0) the flight through (p, v) at t_ref under a and the drag.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ArcFit {
    pub t_ref: f64,
    pub p: [f64; 2],
    pub v: [f64; 2],
    pub accel: [f64; 2],
    /// k of the drag (1/m); 0 for a parabola.
    pub drag_k: f64,
    /// RMS residual per coordinate (m), pooled over both.
    pub rms: f64,
    pub n: usize,
    /// Variance factor of v at t_ref: var = σ² · factor, for a per-coordinate noise σ.
    pub v_factor: f64,
    /// Mean of t − t_ref and the sum of squares about it, for prediction intervals.
    s_mean: f64,
    s_ss: f64,
}

impl ArcFit {
    pub fn position(&self, t: f64) -> [f64; 2] {
        let s = t - self.t_ref;
        if self.drag_k > 0.0 {
            return fly(self.accel, self.drag_k, self.p, self.v, s).0;
        }
        [0, 1].map(|i| self.p[i] + self.v[i] * s + 0.5 * self.accel[i] * s * s)
    }

    /// [`Self::position`] at each of `ts`, in one integration sweep with drag.
    pub fn positions(&self, ts: &[f64]) -> Vec<[f64; 2]> {
        if self.drag_k > 0.0 {
            let offsets: Vec<f64> = ts.iter().map(|t| t - self.t_ref).collect();
            return fly_to_each(self.accel, self.drag_k, self.p, self.v, &offsets);
        }
        ts.iter().map(|&t| self.position(t)).collect()
    }

    pub fn velocity(&self, t: f64) -> [f64; 2] {
        let s = t - self.t_ref;
        if self.drag_k > 0.0 {
            return fly(self.accel, self.drag_k, self.p, self.v, s).1;
        }
        [0, 1].map(|i| self.v[i] + self.accel[i] * s)
    }

    /// Variance of the arc's position at t relative to the noise's: 1/n + (s − s̄)²/Σ(s − s̄)².
    pub fn position_factor(&self, t: f64) -> f64 {
        let s = t - self.t_ref - self.s_mean;
        1.0 / self.n as f64 + s * s / self.s_ss.max(1e-300)
    }
}

/// Fits an arc with acceleration `accel` and drag `drag_k` (0 for none) through `points` (at
/// least two at distinct times).
pub fn fit_arc_with_drag(
    points: &[Point],
    accel: [f64; 2],
    drag_k: f64,
    t_ref: f64,
) -> Option<ArcFit> {
    if drag_k == 0.0 {
        return fit_arc(points, accel, t_ref);
    }
    // Start from the parabola whose acceleration includes the drag at the points' mean time:
    // within a few iterations of the flight with drag.
    let start = fit_arc_with_mean_drag(points, accel, drag_k, t_ref)?;
    let offsets: Vec<f64> = points.iter().map(|p| p.t - t_ref).collect();
    let (p, v) = fit_flight(
        points,
        start.v,
        &|v| fly_to_each(accel, drag_k, [0.0; 2], *v, &offsets),
        &|vs| fly_each_to_each([accel; 2], drag_k, [[0.0; 2]; 2], *vs, &offsets),
    )?;
    let mut fit = ArcFit {
        p,
        v,
        accel,
        drag_k,
        ..start
    };
    fit.rms = rms_residual(points, &fit);
    Some(fit)
}

/// The parabola through `points` whose acceleration is `accel` and the drag `drag_k` at the
/// points' mean time. Over a few frames the drag's acceleration changes by little (its change
/// over 0.1 s of a table-tennis ball at 3 m/s bends the path by under 0.1 mm from the
/// parabola's), so this is the flight with drag to what a scan for impacts needs, in closed form.
fn fit_arc_with_mean_drag(
    points: &[Point],
    accel: [f64; 2],
    drag_k: f64,
    t_ref: f64,
) -> Option<ArcFit> {
    let parabola = fit_arc(points, accel, t_ref)?;
    if drag_k == 0.0 {
        return Some(parabola);
    }
    let t_mean = points.iter().map(|p| p.t).sum::<f64>() / points.len() as f64;
    let with_mean_drag = acceleration(accel, drag_k, parabola.velocity(t_mean));
    fit_arc(points, with_mean_drag, t_ref)
}

/// A flight's displacement from its start at each point, for parameters θ.
type Displacement<'a, const N: usize> = dyn Fn(&[f64; N]) -> Vec<[f64; 2]> + 'a;

/// [`Displacement`] for N θs at once.
type Displacements<'a, const N: usize> = dyn Fn(&[[f64; N]; N]) -> [Vec<[f64; 2]>; N] + 'a;

/// Gauss–Newton for the parameters θ of a flight whose displacement from its start is
/// `displacement(θ)` at each point (`displacements` gives it for N θs at once); the start
/// position p enters linearly and is eliminated (drag does not depend on position). The
/// Jacobian (by forward differences, its N shifted flights flown together) is computed at the
/// start and every third step: drag is a correction to a parabola, so it changes little.
/// Returns (p, θ).
fn fit_flight<const N: usize>(
    points: &[Point],
    theta: [f64; N],
    displacement: &Displacement<'_, N>,
    displacements: &Displacements<'_, N>,
) -> Option<([f64; 2], [f64; N])> {
    let n = points.len() as f64;
    // Residuals q − D(θ), centred (the mean is p's), flattened.
    let centred_residuals = |d: &[[f64; 2]]| -> (Vec<f64>, [f64; 2]) {
        let mut m = [0.0; 2];
        for (p, x) in points.iter().zip(d) {
            m[0] += (p.q[0] - x[0]) / n;
            m[1] += (p.q[1] - x[1]) / n;
        }
        let e = points
            .iter()
            .zip(d)
            .flat_map(|(p, x)| [p.q[0] - x[0] - m[0], p.q[1] - x[1] - m[1]])
            .collect();
        (e, m)
    };
    let mut theta = theta;
    let mut d = displacement(&theta);
    let mut jacobian: Option<nalgebra::DMatrix<f64>> = None;
    for iteration in 0..20 {
        if jacobian.is_none() || iteration % 3 == 0 {
            let mut j = nalgebra::DMatrix::<f64>::zeros(2 * points.len(), N);
            let steps: [f64; N] = theta.map(|x| 1e-6 * (1.0 + x.abs()));
            let shifted: [[f64; N]; N] = std::array::from_fn(|c| {
                let mut t = theta;
                t[c] += steps[c];
                t
            });
            let (base, _) = centred_residuals(&d);
            for (c, moved) in displacements(&shifted).iter().enumerate() {
                let h = steps[c];
                let (moved, _) = centred_residuals(moved);
                for (r, (a, b)) in moved.iter().zip(&base).enumerate() {
                    // The residual falls as D rises: J = −∂e/∂θ.
                    j[(r, c)] = (b - a) / h;
                }
            }
            jacobian = Some(j);
        }
        let j = jacobian.as_ref()?;
        let (e, _) = centred_residuals(&d);
        let e = nalgebra::DVector::from_vec(e);
        let step = (j.transpose() * j).lu().solve(&(j.transpose() * e))?;
        for c in 0..N {
            theta[c] += step[c];
        }
        if theta.iter().any(|x| !x.is_finite()) {
            return None;
        }
        d = displacement(&theta);
        let scale = 1.0 + theta.iter().map(|x| x.abs()).fold(0.0, f64::max);
        // Velocities to 10⁻¹⁰ of the largest parameter: positions to well under 10⁻⁷ m.
        if step.norm() <= 1e-10 * scale {
            break;
        }
    }
    let (_, p) = centred_residuals(&d);
    Some((p, theta))
}

/// The squared distance of each point from `fit` (one integration sweep with drag).
fn squared_residuals(points: &[Point], fit: &ArcFit) -> Vec<f64> {
    let ts: Vec<f64> = points.iter().map(|p| p.t).collect();
    points
        .iter()
        .zip(fit.positions(&ts))
        .map(|(pt, q)| (pt.q[0] - q[0]).powi(2) + (pt.q[1] - q[1]).powi(2))
        .collect()
}

/// RMS residual per coordinate of `fit` at `points` (two parameters per coordinate).
fn rms_residual(points: &[Point], fit: &ArcFit) -> f64 {
    let ss: f64 = squared_residuals(points, fit).iter().sum();
    let dof = (2 * points.len()).saturating_sub(4).max(1) as f64;
    (ss / dof).sqrt()
}

/// Fits an arc with acceleration `accel` through `points` (at least two at distinct times).
pub fn fit_arc(points: &[Point], accel: [f64; 2], t_ref: f64) -> Option<ArcFit> {
    let n = points.len();
    if n < 2 {
        return None;
    }
    let (mut s1, mut s2) = (0.0, 0.0);
    for p in points {
        let s = p.t - t_ref;
        s1 += s;
        s2 += s * s;
    }
    let nf = n as f64;
    let det = nf * s2 - s1 * s1;
    if !(det.is_finite() && det > 1e-12 * nf * s2.max(1e-300)) {
        return None;
    }
    let mut p = [0.0; 2];
    let mut v = [0.0; 2];
    for i in 0..2 {
        // y = q − ½ a s² is linear in s: y = p + v s.
        let (mut sy, mut ssy) = (0.0, 0.0);
        for pt in points {
            let s = pt.t - t_ref;
            let y = pt.q[i] - 0.5 * accel[i] * s * s;
            sy += y;
            ssy += s * y;
        }
        p[i] = (s2 * sy - s1 * ssy) / det;
        v[i] = (nf * ssy - s1 * sy) / det;
    }
    let mut fit = ArcFit {
        t_ref,
        p,
        v,
        accel,
        drag_k: 0.0,
        rms: 0.0,
        n,
        v_factor: nf / det,
        s_mean: s1 / nf,
        s_ss: s2 - s1 * s1 / nf,
    };
    fit.rms = rms_residual(points, &fit);
    Some(fit)
}

/// [`fit_arc`], then once more without the points more than `k` noise levels from the first fit
/// (a frame blurred across an impact, a detection on a hand). `sigma` is the noise floor (m).
pub fn fit_arc_robust(
    points: &[Point],
    accel: [f64; 2],
    drag_k: f64,
    t_ref: f64,
    sigma: f64,
    k: f64,
) -> Option<ArcFit> {
    refit_without_outliers(points, sigma, k, &|pts| {
        fit_arc_with_drag(pts, accel, drag_k, t_ref)
    })
}

/// `fit`, then once more without the points more than `k` noise levels (`sigma` the floor)
/// from the first fit.
fn refit_without_outliers(
    points: &[Point],
    sigma: f64,
    k: f64,
    fit: &dyn Fn(&[Point]) -> Option<ArcFit>,
) -> Option<ArcFit> {
    let first = fit(points)?;
    let limit = k * first.rms.max(sigma);
    let kept: Vec<Point> = points
        .iter()
        .zip(squared_residuals(points, &first))
        .filter(|(_, d2)| d2.sqrt() <= limit)
        .map(|(pt, _)| *pt)
        .collect();
    if kept.len() == points.len() || kept.len() < 3 {
        return Some(first);
    }
    fit(&kept)
}

/// Least-squares parabola with a free acceleration through `points` (at least four): the
/// acceleration (units of q per s²), to compare with gravity.
pub fn fit_free_acceleration(points: &[Point]) -> Option<[f64; 2]> {
    if points.len() < 4 {
        return None;
    }
    let t0 = points.iter().map(|p| p.t).sum::<f64>() / points.len() as f64;
    let mut out = [0.0; 2];
    for (i, o) in out.iter_mut().enumerate() {
        // Normal equations of q = c0 + c1 s + c2 s².
        let mut m = nalgebra::Matrix3::<f64>::zeros();
        let mut b = nalgebra::Vector3::<f64>::zeros();
        for p in points {
            let s = p.t - t0;
            let row = nalgebra::Vector3::new(1.0, s, s * s);
            m += row * row.transpose();
            b += row * p.q[i];
        }
        let c = m.lu().solve(&b)?;
        *o = 2.0 * c[2];
    }
    Some(out)
}

/// Where two arcs meet: the two arcs share their acceleration, so their difference
/// d(t) = Δp + Δv (t − t_ref) is linear; the meeting time minimises |d(t)|.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Meeting {
    pub t: f64,
    /// |d(t)| at the meeting (m): zero when the arcs truly cross.
    pub miss: f64,
    /// Δv = v⁺ − v⁻ (m/s): along the surface's normal for a frictionless impact.
    pub dv: [f64; 2],
}

pub fn meeting(before: &ArcFit, after: &ArcFit) -> Option<Meeting> {
    let linear = meeting_of_parabolas(before, after)?;
    // Arcs that meet far from where they were split (no impact between them, as most of a
    // scan's splits) are not worth refining: their meeting only says there is none here.
    if (before.drag_k == 0.0 && after.drag_k == 0.0) || (linear.t - before.t_ref).abs() > 0.2 {
        return Some(linear);
    }
    // With drag d(t) is not linear: Gauss–Newton on |d(t)|² from the parabolas' meeting,
    // d'(t) = Δv(t).
    let mut t = linear.t;
    let diff = |t: f64| {
        let (pa, pb) = (after.position(t), before.position(t));
        let (va, vb) = (after.velocity(t), before.velocity(t));
        (
            [pa[0] - pb[0], pa[1] - pb[1]],
            [va[0] - vb[0], va[1] - vb[1]],
        )
    };
    for _ in 0..8 {
        let (d, dv) = diff(t);
        let dv2 = dv[0] * dv[0] + dv[1] * dv[1];
        if dv2.is_nan() || dv2 <= 0.0 {
            return None;
        }
        let step = (d[0] * dv[0] + d[1] * dv[1]) / dv2;
        t -= step;
        // The drag moves the meeting by a fraction of the parabolas' miss: far from it, the
        // search diverged (arcs nearly parallel), and there is no meeting to refine.
        if t.is_nan() || (t - linear.t).abs() >= 1.0 {
            return None;
        }
        if step.abs() < 1e-12 {
            break;
        }
    }
    let (d, dv) = diff(t);
    Some(Meeting {
        t,
        miss: d[0].hypot(d[1]),
        dv,
    })
}

fn meeting_of_parabolas(before: &ArcFit, after: &ArcFit) -> Option<Meeting> {
    let t_ref = before.t_ref;
    let pa = after.position(t_ref);
    let va = after.velocity(t_ref);
    let dp = [pa[0] - before.p[0], pa[1] - before.p[1]];
    let dv = [va[0] - before.v[0], va[1] - before.v[1]];
    let dv2 = dv[0] * dv[0] + dv[1] * dv[1];
    if dv2.is_nan() || dv2 <= 0.0 {
        return None;
    }
    let s = -(dp[0] * dv[0] + dp[1] * dv[1]) / dv2;
    let miss = ((dp[0] + dv[0] * s).powi(2) + (dp[1] + dv[1] * s).powi(2)).sqrt();
    Some(Meeting {
        t: t_ref + s,
        miss,
        dv,
    })
}

/// Least-squares flight with a free acceleration and drag `drag_k` through `points` (at least
/// five): the acceleration a (units of q per s²) and the residual sum of squares. For k = 0 the
/// flight is a free parabola ([`fit_free_acceleration`]'s); with drag, Gauss–Newton over (v, a)
/// from it, the start position eliminated.
pub fn fit_free_flight(points: &[Point], drag_k: f64) -> Option<([f64; 2], f64)> {
    let fit = fit_free_flight_arc(points, drag_k)?;
    let ss: f64 = squared_residuals(points, &fit).iter().sum();
    Some((fit.accel, ss))
}

/// The residuals (measured − fitted, m) of [`fit_free_flight`], point by point.
pub fn free_flight_residuals(points: &[Point], drag_k: f64) -> Option<Vec<[f64; 2]>> {
    let fit = fit_free_flight_arc(points, drag_k)?;
    let ts: Vec<f64> = points.iter().map(|p| p.t).collect();
    Some(
        points
            .iter()
            .zip(fit.positions(&ts))
            .map(|(pt, q)| [pt.q[0] - q[0], pt.q[1] - q[1]])
            .collect(),
    )
}

fn fit_free_flight_arc(points: &[Point], drag_k: f64) -> Option<ArcFit> {
    if points.len() < 5 {
        return None;
    }
    let a0 = fit_free_acceleration(points)?;
    let t_ref = points.iter().map(|p| p.t).sum::<f64>() / points.len() as f64;
    let mut fit = fit_arc(points, a0, t_ref)?;
    if drag_k > 0.0 {
        let offsets: Vec<f64> = points.iter().map(|p| p.t - t_ref).collect();
        let start = [fit.v[0], fit.v[1], a0[0], a0[1]];
        let (p, theta) = fit_flight(
            points,
            start,
            &|x| fly_to_each([x[2], x[3]], drag_k, [0.0; 2], [x[0], x[1]], &offsets),
            &|xs| {
                let (a, v) = (xs.map(|x| [x[2], x[3]]), xs.map(|x| [x[0], x[1]]));
                fly_each_to_each(a, drag_k, [[0.0; 2]; 4], v, &offsets)
            },
        )?;
        fit = ArcFit {
            p,
            v: [theta[0], theta[1]],
            accel: [theta[2], theta[3]],
            drag_k,
            ..fit
        };
    }
    Some(fit)
}

/// What the track says about a velocity jump at one time.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct JumpEvidence {
    pub before: ArcFit,
    pub after: ArcFit,
    pub meeting: Meeting,
    /// |Δv| over its standard deviation.
    pub z: f64,
    /// v⁻ and v⁺ at the meeting time (m/s).
    pub v_minus: [f64; 2],
    pub v_plus: [f64; 2],
    /// Whether the ball approaches the surface before and leaves it after: with the normal
    /// n = Δv/|Δv| (the impulse's direction), v⁻·n < 0 < v⁺·n.
    pub reverses: bool,
    /// Standard deviation of each coordinate of v⁻ and v⁺ (m/s), from the arcs' residuals.
    pub v_minus_sd: f64,
    pub v_plus_sd: f64,
    /// Standard deviation of the meeting time (s): the arcs' misplacement at it along the jump,
    /// over |Δv| (each arc's position variance there, σ²·(1/n + (s − s̄)²/Σ(s − s̄)²)).
    pub meeting_sd_s: f64,
}

impl JumpEvidence {
    pub fn dv_norm(&self) -> f64 {
        self.meeting.dv[0].hypot(self.meeting.dv[1])
    }

    /// The unit normal n = Δv/|Δv| and the normal velocities v⁻·n, v⁺·n.
    fn normal_speeds(&self) -> ([f64; 2], f64, f64) {
        let d = self.dv_norm();
        let n = [self.meeting.dv[0] / d, self.meeting.dv[1] / d];
        let dot = |v: [f64; 2]| v[0] * n[0] + v[1] * n[1];
        (n, dot(self.v_minus), dot(self.v_plus))
    }

    /// r = −v⁺·n / v⁻·n of the arcs, None when the ball does not approach.
    pub fn restitution(&self) -> Option<f64> {
        let (_, vm, vp) = self.normal_speeds();
        (vm != 0.0).then(|| -vp / vm)
    }

    /// Standard deviation of [`Self::restitution`] from the arcs' velocity noise (first order).
    pub fn restitution_sd(&self) -> Option<f64> {
        let (_, vm, vp) = self.normal_speeds();
        let r = self.restitution()?;
        Some(r.abs() * ((self.v_plus_sd / vp).powi(2) + (self.v_minus_sd / vm).powi(2)).sqrt())
    }

    /// Standard deviation of the impulse's direction (rad): that of the surface's angle.
    pub fn angle_sd_rad(&self) -> f64 {
        1.0 / self.z
    }
}

/// Compares the arcs fitted to `before` and `after` (each at least three points; `sigma` the
/// noise floor in m). None when a side has too few points or the fit is degenerate.
pub fn jump_evidence(
    before: &[Point],
    after: &[Point],
    accel: [f64; 2],
    drag_k: f64,
    sigma: f64,
) -> Option<JumpEvidence> {
    jump_evidence_of(before, after, sigma, &|pts, t_ref| {
        fit_arc_robust(pts, accel, drag_k, t_ref, sigma, 4.0)
    })
}

/// [`jump_evidence`] with each side's arc fitted by `fit` (the points and t_ref).
fn jump_evidence_of(
    before: &[Point],
    after: &[Point],
    sigma: f64,
    fit: &dyn Fn(&[Point], f64) -> Option<ArcFit>,
) -> Option<JumpEvidence> {
    if before.len() < 3 || after.len() < 3 {
        return None;
    }
    let t_ref = 0.5 * (before.last()?.t + after.first()?.t);
    let b = fit(before, t_ref)?;
    let a = fit(after, t_ref)?;
    let m = meeting(&b, &a)?;
    let noise = |f: &ArcFit| f.rms.max(sigma);
    let sd = (noise(&b).powi(2) * b.v_factor + noise(&a).powi(2) * a.v_factor).sqrt();
    let dvn = m.dv[0].hypot(m.dv[1]);
    let n = [m.dv[0] / dvn, m.dv[1] / dvn];
    let v_minus = b.velocity(m.t);
    let v_plus = a.velocity(m.t);
    let dot = |v: [f64; 2]| v[0] * n[0] + v[1] * n[1];
    Some(JumpEvidence {
        before: b,
        after: a,
        meeting: m,
        z: dvn / sd.max(1e-300),
        v_minus,
        v_plus,
        reverses: dot(v_minus) < 0.0 && dot(v_plus) > 0.0,
        v_minus_sd: noise(&b) * b.v_factor.sqrt(),
        v_plus_sd: noise(&a) * a.v_factor.sqrt(),
        meeting_sd_s: (noise(&b).powi(2) * b.position_factor(m.t)
            + noise(&a).powi(2) * a.position_factor(m.t))
        .sqrt()
            / dvn,
    })
}

/// An arc whose RMS residual exceeds this many noise levels is not one clean flight.
pub const CLEAN_ARC_NOISE: f64 = 4.0;

/// The ends of the flights [`ImpactSearch::flight_end`] found, by their points and the search's
/// model (a pure function of those; a few hundred at most in one analysis), shared by the
/// threads an analysis runs on.
static FLIGHT_ENDS: std::sync::LazyLock<
    std::sync::Mutex<std::collections::HashMap<Vec<u64>, Option<f64>>>,
> = std::sync::LazyLock::new(Default::default);

/// Flight ends kept before the memo is emptied (a batch analyses many recordings).
const FLIGHT_ENDS_KEPT: usize = 4096;

/// A scan over this many splits or more runs on two threads.
const PARALLEL_SCAN_SPLITS: usize = 200;

/// Settings of the search for impacts in a track.
#[derive(Debug, Clone, Copy)]
pub struct ImpactSearch {
    pub accel: [f64; 2],
    /// The drag of the flights (k, 1/m; 0 for parabolas).
    pub drag_k: f64,
    /// Nominal frame interval (s).
    pub frame_dt: f64,
    /// Noise of a position (m): a floor, or the track's own ([`ImpactSearch::estimate_noise`]).
    pub sigma: f64,
    /// Smallest |Δv| over its standard deviation that counts as a jump.
    pub min_z: f64,
    /// Smallest |Δv| (m/s) that counts as a jump.
    pub min_dv: f64,
    /// Frames nearer an impact than this (s) are left out of the arcs (blurred across it).
    pub guard_s: f64,
    /// Half the camera's exposure (s; 0 when unknown or sharp): a frame closer than this before
    /// an impact was exposed across it, and ends the clean flight before it.
    pub half_exposure_s: f64,
    /// At most this many points per side in a fit.
    pub max_points: usize,
}

impl ImpactSearch {
    pub fn new(accel: [f64; 2], frame_dt: f64, sigma: f64) -> Self {
        ImpactSearch {
            accel,
            drag_k: 0.0,
            frame_dt,
            sigma,
            min_z: 8.0,
            min_dv: 0.1,
            guard_s: 0.75 * frame_dt,
            half_exposure_s: 0.0,
            // A quarter of a second per side: long enough to average the noise, short enough
            // that a gravity a percent off (a scale a percent off) leaves no visible residual.
            max_points: ((0.25 / frame_dt).round() as usize).clamp(6, 40),
        }
    }

    /// The points of `pts` (sorted by time) in (lo, hi), at most `max_points` of them nearest
    /// to `near`.
    fn side(&self, pts: &[Point], lo: f64, hi: f64, near_end: bool) -> Vec<Point> {
        let inside: Vec<Point> = pts
            .iter()
            .copied()
            .filter(|p| p.t > lo && p.t < hi)
            .collect();
        if inside.len() <= self.max_points {
            return inside;
        }
        if near_end {
            inside[inside.len() - self.max_points..].to_vec()
        } else {
            inside[..self.max_points].to_vec()
        }
    }

    /// The evidence for an impact near `t` with the arcs taken from (lo, t) and (t, hi), frames
    /// within the guard of `t` left out.
    pub fn evidence_at(&self, pts: &[Point], t: f64, lo: f64, hi: f64) -> Option<JumpEvidence> {
        let before = self.side(pts, lo, t - self.guard_s, true);
        let after = self.side(pts, t + self.guard_s, hi, false);
        jump_evidence(&before, &after, self.accel, self.drag_k, self.sigma)
    }

    /// Whether both arcs are clean flights: residuals within [`CLEAN_ARC_NOISE`] noise levels
    /// (an arc across an unseen impact leaves far more).
    pub fn clean(&self, e: &JumpEvidence) -> bool {
        e.before.rms <= CLEAN_ARC_NOISE * self.sigma && e.after.rms <= CLEAN_ARC_NOISE * self.sigma
    }

    /// Whether evidence shows an impact.
    pub fn is_impact(&self, e: &JumpEvidence) -> bool {
        e.z >= self.min_z && e.dv_norm() >= self.min_dv && e.reverses && self.clean(e)
    }

    /// The track's noise (m): the median RMS residual of one arc through short windows of it
    /// (most windows hold no impact), never under `self.sigma`.
    pub fn estimate_noise(&self, pts: &[Point]) -> f64 {
        let m = self.window();
        let mut rms: Vec<f64> = pts
            .windows(2 * m)
            .step_by(m)
            .filter_map(|w| fit_arc_with_drag(w, self.accel, self.drag_k, w[0].t).map(|f| f.rms))
            .collect();
        if rms.is_empty() {
            return self.sigma;
        }
        rms.sort_by(|a, b| a.total_cmp(b));
        rms[rms.len() / 2].max(self.sigma)
    }

    /// Points per side in the scan for jumps: 40 ms of frames, 3 to 10.
    fn window(&self) -> usize {
        ((0.04 / self.frame_dt).round() as usize).clamp(3, 10)
    }

    /// Where the flight that starts after an impact at `t` ends (s): the last point before the
    /// track leaves the arc fitted to the flight so far (two points in a row more than
    /// [`CLEAN_ARC_NOISE`] noise levels off it), or the last point before `t_next` whose
    /// exposure ended before it. None when the flight has fewer than three points.
    ///
    /// A frame exposed across the next impact shows the mean of both arcs, and can be a pixel
    /// off yet within the noise test: at 30 fps with a full exposure such frames read as an air
    /// drag of k = 0.24 /m on exact positions.
    pub fn flight_end(&self, pts: &[Point], t: f64, t_next: f64) -> Option<f64> {
        let flight: Vec<Point> = pts
            .iter()
            .copied()
            .filter(|p| p.t > t + self.guard_s && p.t < t_next - self.half_exposure_s)
            .collect();
        if flight.len() < 3 {
            return None;
        }
        // The same flight is ended for the drag estimate, the gravity check, the readout
        // estimate and each run of the observer: its end is kept, by everything it depends on.
        let model = [
            self.accel[0],
            self.accel[1],
            self.drag_k,
            self.sigma,
            self.frame_dt,
        ];
        let mut key: Vec<u64> = model.map(f64::to_bits).to_vec();
        key.extend(
            flight
                .iter()
                .flat_map(|p| [p.t, p.q[0], p.q[1]].map(f64::to_bits)),
        );
        let memo = || FLIGHT_ENDS.lock().unwrap_or_else(|e| e.into_inner());
        if let Some(end) = memo().get(&key) {
            return *end;
        }
        let end = self.end_of_flight(&flight);
        let mut kept = memo();
        if kept.len() >= FLIGHT_ENDS_KEPT {
            kept.clear();
        }
        kept.insert(key, end);
        end
    }

    /// [`Self::flight_end`] of the flight's points (at least three).
    fn end_of_flight(&self, flight: &[Point]) -> Option<f64> {
        // A point is off the arc when it lies more than CLEAN_ARC_NOISE standard deviations of
        // a new measurement (noise plus the arc's own uncertainty there) from the arc.
        let off = |f: &ArcFit, p: &Point| {
            let q = f.position(p.t);
            let sd = self.sigma * (1.0 + f.position_factor(p.t)).sqrt();
            (p.q[0] - q[0]).hypot(p.q[1] - q[1]) > CLEAN_ARC_NOISE * sd.max(f.rms)
        };
        // The arc through the recent points only: a model gravity slightly off (a scale error)
        // bends a long arc away from the track, but not a short one.
        let recent = ((0.1 / self.frame_dt).round() as usize).max(8);
        let mut end = 3;
        while end < flight.len() {
            let from = end.saturating_sub(recent);
            let fit =
                fit_arc_with_drag(&flight[from..end], self.accel, self.drag_k, flight[from].t)?;
            if off(&fit, &flight[end]) && flight.get(end + 1).is_none_or(|p| off(&fit, p)) {
                break;
            }
            end += 1;
        }
        Some(flight[end - 1].t)
    }

    /// The splits k of `ks` where the m points up to k and the m after it show an impact, with
    /// its z.
    fn scan(&self, pts: &[Point], ks: std::ops::Range<usize>) -> Vec<(usize, f64)> {
        let m = self.window();
        ks.filter_map(|k| {
            let before = &pts[k + 1 - m..=k];
            let after = &pts[k + 1..k + 1 + m];
            // A long gap in the track is no place to look for a jump.
            if after[0].t - before[m - 1].t > 4.0 * self.frame_dt {
                return None;
            }
            // Each side's arc with the drag at its mean time, in closed form: over a window of
            // a few frames that is the flight with drag to a small fraction of the noise, and
            // the candidates it finds are refined below with the drag integrated.
            let (accel, drag_k, sigma) = (self.accel, self.drag_k, self.sigma);
            jump_evidence_of(before, after, sigma, &|pts, t_ref| {
                refit_without_outliers(pts, sigma, 4.0, &|p| {
                    fit_arc_with_mean_drag(p, accel, drag_k, t_ref)
                })
            })
            .filter(|e| self.is_impact(e))
            .map(|e| (k, e.z))
        })
        .collect()
    }

    /// Impacts found in a track alone: velocity jumps between short windows, each refined by the
    /// arcs between its neighbours to the time where they meet.
    pub fn find(&self, pts: &[Point]) -> Vec<JumpEvidence> {
        let m = self.window();
        if pts.len() < 2 * m {
            return Vec::new();
        }
        // 1. Scan: the jump between the m points up to k and the m points after k, in two
        //    halves side by side (each split's fits are its own).
        let first_split = m - 1;
        let scores = crate::parallel::in_two_halves(
            pts.len() - m - first_split,
            PARALLEL_SCAN_SPLITS,
            |r| self.scan(pts, r.start + first_split..r.end + first_split),
        );
        // 2. One candidate per run of splits: the strongest.
        let mut candidates: Vec<f64> = Vec::new();
        let mut i = 0;
        while i < scores.len() {
            let mut j = i;
            while j + 1 < scores.len() && scores[j + 1].0 <= scores[j].0 + m {
                j += 1;
            }
            let best = scores[i..=j]
                .iter()
                .max_by(|a, b| a.1.total_cmp(&b.1))
                .map(|s| s.0)
                .unwrap_or(scores[i].0);
            candidates.push(0.5 * (pts[best].t + pts[best + 1].t));
            i = j + 1;
        }
        // 3. Refine each against the arcs up to its neighbours, twice (the meeting time moves
        //    the guard).
        let mut times = candidates;
        let mut out: Vec<Option<JumpEvidence>> = vec![None; times.len()];
        for _ in 0..2 {
            for k in 0..times.len() {
                let lo = if k > 0 {
                    times[k - 1] + self.guard_s
                } else {
                    f64::NEG_INFINITY
                };
                let hi = times.get(k + 1).map_or(f64::INFINITY, |t| t - self.guard_s);
                out[k] = self.evidence_at(pts, times[k], lo, hi);
                if let Some(e) = out[k] {
                    // Keep the refined time only if it stays between the neighbours.
                    if e.meeting.t > lo && e.meeting.t < hi {
                        times[k] = e.meeting.t;
                    }
                }
            }
        }
        out.into_iter()
            .flatten()
            .filter(|e| self.is_impact(e))
            .collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const G: [f64; 2] = [0.0, -9.81];

    fn arc_points(t0: f64, t1: f64, dt: f64, p: [f64; 2], v: [f64; 2]) -> Vec<Point> {
        let mut out = Vec::new();
        let mut t = t0;
        while t < t1 {
            let s = t - t0;
            out.push(Point {
                t,
                q: [p[0] + v[0] * s, p[1] + v[1] * s - 4.905 * s * s],
            });
            t += dt;
        }
        out
    }

    #[test]
    fn a_flight_is_ended_where_it_leaves_its_arc_and_the_kept_end_follows_its_points() {
        let dt = 1.0 / 60.0;
        let mut pts = arc_points(0.0, 0.5, dt, [0.0, 1.0], [0.3, 2.0]);
        let search = ImpactSearch::new(G, dt, 1e-4);
        let whole = search.flight_end(&pts, -1.0, 1.0).unwrap();
        assert_eq!(whole, pts[pts.len() - 1].t);
        // Asked again: the same end, kept.
        assert_eq!(search.flight_end(&pts, -1.0, 1.0), Some(whole));
        // The same times but two points off the arc: a new end, not the kept one.
        for p in &mut pts[20..22] {
            p.q[1] += 0.05;
        }
        assert_eq!(search.flight_end(&pts, -1.0, 1.0), Some(pts[19].t));
        // Another model (drag) is another flight.
        let mut with_drag = search;
        with_drag.drag_k = 0.1;
        assert_eq!(
            with_drag.flight_end(&pts, -1.0, 1.0),
            with_drag.end_of_flight(&pts)
        );
    }

    #[test]
    fn fit_recovers_an_exact_arc() {
        let pts = arc_points(0.0, 0.3, 1.0 / 30.0, [0.1, 1.0], [0.5, 2.0]);
        let f = fit_arc(&pts, G, 0.0).unwrap();
        assert!((f.p[0] - 0.1).abs() < 1e-12 && (f.p[1] - 1.0).abs() < 1e-12);
        assert!((f.v[0] - 0.5).abs() < 1e-12 && (f.v[1] - 2.0).abs() < 1e-12);
        assert!(f.rms < 1e-12);
        let a = fit_free_acceleration(&pts).unwrap();
        assert!((a[1] + 9.81).abs() < 1e-9 && a[0].abs() < 1e-9);
    }

    #[test]
    fn arcs_of_a_bounce_meet_at_the_impact() {
        // A ball at q₂ = 0 with v⁻ = (0.3, −3) at t = 0.5 leaves with v⁺ = (0.3, 2.4).
        let ti = 0.5;
        let dt = 1.0 / 60.0;
        let before: Vec<Point> = arc_points(0.0, 0.49, dt, [0.0, 0.0], [0.0, 0.0])
            .into_iter()
            .map(|p| {
                let s = p.t - ti;
                Point {
                    t: p.t,
                    q: [0.3 * s, -3.0 * s - 4.905 * s * s],
                }
            })
            .collect();
        let after: Vec<Point> = (1..20)
            .map(|k| {
                let t = ti + 0.007 + k as f64 * dt;
                let s = t - ti;
                Point {
                    t,
                    q: [0.3 * s, 2.4 * s - 4.905 * s * s],
                }
            })
            .collect();
        let e = jump_evidence(&before, &after, G, 0.0, 1e-4).unwrap();
        assert!((e.meeting.t - ti).abs() < 1e-9, "{}", e.meeting.t);
        assert!(e.meeting.miss < 1e-9);
        assert!(e.reverses);
        assert!((e.v_minus[1] + 3.0).abs() < 1e-9 && (e.v_plus[1] - 2.4).abs() < 1e-9);
    }

    /// Points of a bounce with drag: the flight that ends at t_i with v⁻ and the one that
    /// starts there with v⁺, sampled at `dt` (the first sample after the impact 7 ms late).
    fn drag_bounce(
        k: f64,
        v_minus: [f64; 2],
        v_plus: [f64; 2],
        dt: f64,
    ) -> (Vec<Point>, Vec<Point>) {
        let ti = 0.5;
        let before = (0..30)
            .map(|j| {
                let t = ti - 0.003 - j as f64 * dt;
                Point {
                    t,
                    q: fly(G, k, [0.0; 2], v_minus, t - ti).0,
                }
            })
            .rev()
            .collect();
        let after = (0..20)
            .map(|j| {
                let t = ti + 0.007 + j as f64 * dt;
                Point {
                    t,
                    q: fly(G, k, [0.0; 2], v_plus, t - ti).0,
                }
            })
            .collect();
        (before, after)
    }

    #[test]
    fn the_meeting_times_sd_is_the_scatter_of_noisy_tracks() {
        // 400 tracks of one bounce (8 frames either side at 60 fps), each coordinate off by
        // 1 mm of Gaussian noise: the meeting times scatter by the sd each evidence states.
        use rand::{Rng, SeedableRng};
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(7);
        let sigma = 1e-3;
        let mut gauss = move || {
            let (u1, u2): (f64, f64) = (rng.gen_range(1e-12..1.0), rng.gen());
            sigma * (-2.0 * u1.ln()).sqrt() * (std::f64::consts::TAU * u2).cos()
        };
        let (before, after) = drag_bounce(0.0, [0.3, -3.0], [0.3, 2.4], 1.0 / 60.0);
        let (before, after) = (&before[before.len() - 8..], &after[..8]);
        let (mut times, mut sds) = (Vec::new(), Vec::new());
        for _ in 0..400 {
            let mut noisy = |pts: &[Point]| -> Vec<Point> {
                pts.iter()
                    .map(|p| Point {
                        t: p.t,
                        q: [p.q[0] + gauss(), p.q[1] + gauss()],
                    })
                    .collect()
            };
            let (b, a) = (noisy(before), noisy(after));
            let e = jump_evidence(&b, &a, G, 0.0, sigma).unwrap();
            times.push(e.meeting.t);
            sds.push(e.meeting_sd_s);
        }
        let n = times.len() as f64;
        let mean = times.iter().sum::<f64>() / n;
        let scatter = (times.iter().map(|t| (t - mean).powi(2)).sum::<f64>() / (n - 1.0)).sqrt();
        sds.sort_by(f64::total_cmp);
        let stated = sds[sds.len() / 2];
        assert!((mean - 0.5).abs() < 4.0 * scatter / n.sqrt(), "{mean}");
        assert!(
            (scatter / stated - 1.0).abs() < 0.15,
            "{scatter} vs {stated}"
        );
    }

    #[test]
    fn the_scans_arc_with_the_mean_drag_follows_a_short_flight_with_drag() {
        // The scan's windows: 3 points at 30 fps (0.067 s) to 10 at 240 fps (0.0375 s), here
        // 0.1 s of a table-tennis ball (v_t 8.5 m/s) at 3.4 m/s, falling and rising.
        let k = crate::drag::drag_constant(8.5);
        for v0 in [[0.3, -3.4], [0.3, 3.4]] {
            let pts: Vec<Point> = (0..7)
                .map(|i| {
                    let t = i as f64 / 60.0;
                    Point {
                        t,
                        q: crate::drag::fly(G, k, [0.0; 2], v0, t).0,
                    }
                })
                .collect();
            let f = fit_arc_with_mean_drag(&pts, G, k, 0.05).unwrap();
            let worst = squared_residuals(&pts, &f)
                .into_iter()
                .fold(0.0f64, f64::max)
                .sqrt();
            // A tenth of a millimetre: a twentieth of a pixel at 500 px/m.
            assert!(worst < 1e-4, "{v0:?}: {worst} m");
            let parabola = fit_arc(&pts, G, 0.05).unwrap();
            assert!(parabola.rms > 10.0 * f.rms, "{} {}", parabola.rms, f.rms);
        }
    }

    #[test]
    fn arcs_with_drag_fit_a_flight_with_drag_exactly_and_meet_at_its_impact() {
        let k = crate::drag::drag_constant(8.5);
        let (before, after) = drag_bounce(k, [0.3, -3.0], [0.3, 2.4], 1.0 / 60.0);
        let f = fit_arc_with_drag(&after, G, k, 0.5).unwrap();
        assert!(
            (f.v[0] - 0.3).abs() < 1e-7 && (f.v[1] - 2.4).abs() < 1e-7,
            "{:?}",
            f.v
        );
        assert!(f.rms < 1e-8, "{}", f.rms);
        let e = jump_evidence(&before, &after, G, k, 1e-4).unwrap();
        assert!((e.meeting.t - 0.5).abs() < 1e-7, "{}", e.meeting.t);
        assert!(e.meeting.miss < 1e-7 && e.reverses);
        assert!((e.v_minus[1] + 3.0).abs() < 1e-6 && (e.v_plus[1] - 2.4).abs() < 1e-6);
        // The parabolas miss it: their velocities are off by the drag over half a second.
        let free = jump_evidence(&before, &after, G, 0.0, 1e-4).unwrap();
        assert!(free.before.rms > 1e-3, "{}", free.before.rms);
        // A free acceleration with the true k is gravity; without drag it is not.
        let (a, ss) = fit_free_flight(&before, k).unwrap();
        assert!(
            (a[1] + 9.81).abs() < 1e-5 && a[0].abs() < 1e-5 && ss < 1e-12,
            "{a:?} {ss}"
        );
        let (a0, ss0) = fit_free_flight(&before, 0.0).unwrap();
        // (0.16 m/s² low over this falling half second.)
        assert!((a0[1] + 9.81).abs() > 0.1 && ss0 > 1e-6, "{a0:?} {ss0}");
    }

    #[test]
    fn no_jump_in_one_flight() {
        let pts = arc_points(0.0, 0.6, 1.0 / 30.0, [0.0, 1.0], [0.2, 2.0]);
        let (b, a) = pts.split_at(9);
        let e = jump_evidence(b, a, G, 0.0, 1e-3).unwrap();
        assert!(e.z < 1.0, "z {}", e.z);
        let search = ImpactSearch::new(G, 1.0 / 30.0, 1e-3);
        assert!(search.find(&pts).is_empty());
    }

    #[test]
    fn finds_every_bounce_of_a_drop() {
        // A ball dropped from 1 m onto q₂ = 0 with r = 0.8, sampled at 30 Hz: exact impacts.
        let r = 0.8;
        let g = 9.81;
        let dt = 1.0 / 30.0;
        let mut impacts = vec![(2.0f64 * 1.0 / g).sqrt()];
        let mut v = (2.0 * g * 1.0f64).sqrt();
        for _ in 0..4 {
            v *= r;
            impacts.push(impacts.last().unwrap() + 2.0 * v / g);
        }
        let height = |t: f64| {
            if t < impacts[0] {
                return 1.0 - 0.5 * g * t * t;
            }
            let mut v = (2.0 * g * 1.0f64).sqrt();
            for w in impacts.windows(2) {
                v *= r;
                if t < w[1] {
                    let s = t - w[0];
                    return v * s - 0.5 * g * s * s;
                }
            }
            0.0
        };
        let t_end = impacts[4];
        let pts: Vec<Point> = (0..)
            .map(|k| k as f64 * dt)
            .take_while(|&t| t < t_end)
            .map(|t| Point {
                t,
                q: [0.1 * t, height(t)],
            })
            .collect();
        let found = ImpactSearch::new(G, dt, 1e-4).find(&pts);
        // The last impact ends the track: it has no arc after it.
        assert_eq!(
            found.len(),
            4,
            "{:?}",
            found.iter().map(|e| e.meeting.t).collect::<Vec<_>>()
        );
        for (e, ti) in found.iter().zip(&impacts) {
            assert!((e.meeting.t - ti).abs() < 1e-6, "{} vs {ti}", e.meeting.t);
        }
    }
}
