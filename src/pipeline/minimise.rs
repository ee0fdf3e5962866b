//! Minima of the analysis's least-squares profiles: one parameter by Brent's method, two on a
//! box by Newton steps on a quadratic model. The profiles (the flights' residual sum of squares
//! against the drag k and the readout τ) are smooth and nearly quadratic, since both parameters
//! bend the flights by a small amount linear in themselves; each evaluation fits every flight, so
//! the methods count evaluations.

/// The minimum of `f` on [lo, hi] and its value, by Brent's method (R. P. Brent, *Algorithms
/// for Minimization without Derivatives*, 1973, ch. 5): a parabola through the three best points
/// where it falls well inside the bracket, a golden-section step where it does not. On the
/// nearly quadratic profiles here a parabola lands within the tolerance in a few evaluations,
/// where golden section alone needs about twenty. x is found to within 5·10⁻⁶·(1 + |x|).
pub(crate) fn brent(f: &dyn Fn(f64) -> f64, lo: f64, hi: f64) -> (f64, f64) {
    // (3 − √5)/2: the golden section's smaller part.
    let c = 0.5 * (3.0 - 5f64.sqrt());
    let (mut a, mut b) = (lo.min(hi), lo.max(hi));
    // x the best point so far, w the second best, v the one before w; e the step before last.
    let mut x = a + c * (b - a);
    let mut fx = f(x);
    let (mut w, mut fw, mut v, mut fv) = (x, fx, x, fx);
    let (mut d, mut e) = (0.0f64, 0.0f64);
    for _ in 0..100 {
        let m = 0.5 * (a + b);
        let tol = 2.5e-6 * (1.0 + x.abs());
        if (x - m).abs() <= 2.0 * tol - 0.5 * (b - a) {
            break;
        }
        let mut parabolic = false;
        if e.abs() > tol {
            // The parabola through (x, w, v): its vertex is x + p/q.
            let r = (x - w) * (fx - fv);
            let mut q = (x - v) * (fx - fw);
            let mut p = (x - v) * q - (x - w) * r;
            q = 2.0 * (q - r);
            if q > 0.0 {
                p = -p;
            } else {
                q = -q;
            }
            let e_before = e;
            e = d;
            // Taken when it moves less than half the step before last, and stays inside.
            if p.abs() < (0.5 * q * e_before).abs() && p > q * (a - x) && p < q * (b - x) {
                d = p / q;
                let u = x + d;
                if u - a < 2.0 * tol || b - u < 2.0 * tol {
                    d = if x < m { tol } else { -tol };
                }
                parabolic = true;
            }
        }
        if !parabolic {
            e = if x < m { b - x } else { a - x };
            d = c * e;
        }
        // Never closer to x than the tolerance: f cannot tell nearer points apart.
        let u = if d.abs() >= tol {
            x + d
        } else {
            x + tol.copysign(d)
        };
        let fu = f(u);
        if fu <= fx {
            if u < x {
                b = x;
            } else {
                a = x;
            }
            (v, fv, w, fw, x, fx) = (w, fw, x, fx, u, fu);
        } else {
            if u < x {
                a = u;
            } else {
                b = u;
            }
            if fu <= fw || w == x {
                (v, fv, w, fw) = (w, fw, u, fu);
            } else if fu <= fv || v == x || v == w {
                (v, fv) = (u, fu);
            }
        }
    }
    (x, fx)
}

/// A quadratic model of a function of two parameters: f(c + d) ≈ f0 + g·d + ½ dᵀ H d.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct Quadratic {
    pub centre: [f64; 2],
    pub value: f64,
    pub gradient: [f64; 2],
    pub hessian: [[f64; 2]; 2],
}

impl Quadratic {
    /// The model of `f` from central differences at `centre` with steps `h` (six evaluations).
    /// The caller keeps centre ± h where f is defined.
    pub fn of(f: &dyn Fn([f64; 2]) -> f64, centre: [f64; 2], h: [f64; 2]) -> Quadratic {
        let at = |dx: f64, dy: f64| f([centre[0] + dx * h[0], centre[1] + dy * h[1]]);
        let f0 = at(0.0, 0.0);
        let (fxp, fxm, fyp, fym, fpp) = (
            at(1.0, 0.0),
            at(-1.0, 0.0),
            at(0.0, 1.0),
            at(0.0, -1.0),
            at(1.0, 1.0),
        );
        let hxx = (fxp - 2.0 * f0 + fxm) / (h[0] * h[0]);
        let hyy = (fyp - 2.0 * f0 + fym) / (h[1] * h[1]);
        let hxy = (fpp - fxp - fyp + f0) / (h[0] * h[1]);
        Quadratic {
            centre,
            value: f0,
            gradient: [(fxp - fxm) / (2.0 * h[0]), (fyp - fym) / (2.0 * h[1])],
            hessian: [[hxx, hxy], [hxy, hyy]],
        }
    }

    /// The model's value at `x`.
    pub fn at(&self, x: [f64; 2]) -> f64 {
        let d = [x[0] - self.centre[0], x[1] - self.centre[1]];
        let h = self.hessian;
        self.value
            + self.gradient[0] * d[0]
            + self.gradient[1] * d[1]
            + 0.5 * (h[0][0] * d[0] * d[0] + 2.0 * h[0][1] * d[0] * d[1] + h[1][1] * d[1] * d[1])
    }

    /// The inverse of the Hessian, None unless it is positive definite.
    pub fn inverse_hessian(&self) -> Option<[[f64; 2]; 2]> {
        let [[a, b], [_, d]] = self.hessian;
        let det = a * d - b * b;
        (a > 0.0 && d > 0.0 && det > 0.0 && det.is_finite())
            .then(|| [[d / det, -b / det], [-b / det, a / det]])
    }

    /// The model's least value on the box [lo, hi]: the interior stationary point when the model
    /// is convex and it lies inside, else the best of each edge's own minimum and the corners.
    pub fn box_minimum(&self, lo: [f64; 2], hi: [f64; 2]) -> [f64; 2] {
        let mut candidates = vec![lo, hi, [lo[0], hi[1]], [hi[0], lo[1]]];
        if let Some(inv) = self.inverse_hessian() {
            let g = self.gradient;
            let x = [
                self.centre[0] - inv[0][0] * g[0] - inv[0][1] * g[1],
                self.centre[1] - inv[1][0] * g[0] - inv[1][1] * g[1],
            ];
            if (0..2).all(|i| x[i] >= lo[i] && x[i] <= hi[i]) {
                candidates.push(x);
            }
        }
        // On an edge where parameter `fixed` is held at `value`, the other's minimum.
        for fixed in 0..2 {
            let free = 1 - fixed;
            for value in [lo[fixed], hi[fixed]] {
                let curvature = self.hessian[free][free];
                if curvature <= 0.0 {
                    continue;
                }
                let d_fixed = value - self.centre[fixed];
                let slope = self.gradient[free] + self.hessian[free][fixed] * d_fixed;
                let mut x = [0.0; 2];
                x[fixed] = value;
                x[free] = (self.centre[free] - slope / curvature).clamp(lo[free], hi[free]);
                candidates.push(x);
            }
        }
        candidates
            .into_iter()
            .min_by(|a, b| self.at(*a).total_cmp(&self.at(*b)))
            .unwrap_or(lo)
    }
}

/// The minimum of `f` on the box [lo, hi] from `start`, by Newton steps on [`Quadratic`] models
/// (steps `h`, stencils kept inside the box) within a trust region that halves when a step fails
/// to lower f. Returns the point and the model at it.
pub(crate) fn newton_on_box(
    f: &dyn Fn([f64; 2]) -> f64,
    start: [f64; 2],
    lo: [f64; 2],
    hi: [f64; 2],
    h: [f64; 2],
) -> Option<([f64; 2], Quadratic)> {
    let inside = |x: [f64; 2]| -> [f64; 2] {
        std::array::from_fn(|i| x[i].clamp(lo[i] + h[i], (hi[i] - h[i]).max(lo[i] + h[i])))
    };
    let clamp = |x: [f64; 2]| -> [f64; 2] { std::array::from_fn(|i| x[i].clamp(lo[i], hi[i])) };
    let mut x = clamp(start);
    let mut fx = f(x);
    if !fx.is_finite() {
        return None;
    }
    let mut radius: [f64; 2] = std::array::from_fn(|i| hi[i] - lo[i]);
    for _ in 0..12 {
        let model = Quadratic::of(f, inside(x), h);
        let region_lo = std::array::from_fn(|i| (x[i] - radius[i]).max(lo[i]));
        let region_hi = std::array::from_fn(|i| (x[i] + radius[i]).min(hi[i]));
        let next = model.box_minimum(region_lo, region_hi);
        let f_next = f(next);
        let small = (0..2).all(|i| (next[i] - x[i]).abs() < 0.02 * h[i]);
        if f_next < fx {
            x = next;
            fx = f_next;
        } else {
            radius = std::array::from_fn(|i| 0.5 * radius[i].min((next[i] - x[i]).abs().max(h[i])));
        }
        if small {
            break;
        }
    }
    Some((x, Quadratic::of(f, inside(x), h)))
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A convex quadratic with its minimum at `m` and correlated parameters (ρ = −0.97, as the
    /// drag and a readout are on an upside-down recording).
    fn valley(m: [f64; 2]) -> impl Fn([f64; 2]) -> f64 {
        move |x: [f64; 2]| {
            let (a, b) = ((x[0] - m[0]) / 0.02, (x[1] - m[1]) / 0.002);
            a * a + b * b + 2.0 * 0.97 * a * b + 3.0
        }
    }

    /// `f` and how many times Brent's method evaluated it.
    fn brent_counted(f: impl Fn(f64) -> f64, lo: f64, hi: f64) -> (f64, f64, usize) {
        let calls = std::cell::Cell::new(0);
        let counted = |x: f64| {
            calls.set(calls.get() + 1);
            f(x)
        };
        let (x, fx) = brent(&counted, lo, hi);
        (x, fx, calls.get())
    }

    #[test]
    fn brent_finds_a_minimum_to_its_tolerance_in_few_evaluations() {
        let close = |x: f64, m: f64| (x - m).abs() <= 5e-6 * (1.0 + m.abs());
        // A profile's shape: nearly quadratic, as SS(k) of a drag is on its bracket. A parabola
        // is found at once; golden section took about twenty evaluations for these brackets.
        for (m, lo, hi) in [(0.12, 0.04, 0.35), (0.0071, 0.0, 0.016), (-3.0, -10.0, 4.0)] {
            let (x, fx, calls) = brent_counted(|x| 2.0 + (x - m).powi(2) / 1e-4, lo, hi);
            assert!(close(x, m) && (fx - 2.0).abs() < 1e-3, "{m}: {x} {fx}");
            assert!(calls <= 8, "{m}: {calls} evaluations");
            // Skewed: a quartic beside the quadratic.
            let skewed = |x: f64| (x - m).powi(2) + 40.0 * (x - m).powi(4) + 0.3 * (x - m).powi(3);
            let (x, _, calls) = brent_counted(skewed, lo, hi);
            assert!(close(x, m), "skewed {m}: {x}");
            assert!(calls <= 20, "skewed {m}: {calls} evaluations");
        }
        // Not smooth at its minimum: the golden steps still close in.
        let (x, _, _) = brent_counted(|x| (x - 0.3).abs().powf(1.5), 0.0, 1.0);
        assert!(close(x, 0.3), "{x}");
    }

    #[test]
    fn brent_stays_in_its_bracket_and_survives_an_undefined_part() {
        // Least at an end: within the tolerance of it, never beyond.
        let (x, _, _) = brent_counted(|x| x, 0.2, 0.9);
        assert!((0.2..0.2 + 1e-5).contains(&x), "{x}");
        let (x, _, _) = brent_counted(|x| -x, 0.2, 0.9);
        assert!((0.9 - 1e-5..=0.9).contains(&x), "{x}");
        // A fit that fails beyond 0.6 (a profile is infinite there).
        let f = |x: f64| {
            if x > 0.6 {
                f64::INFINITY
            } else {
                (x - 0.5).powi(2)
            }
        };
        let (x, fx, _) = brent_counted(f, 0.0, 1.0);
        assert!((x - 0.5).abs() < 1e-5 && fx.is_finite(), "{x} {fx}");
        // The ends given either way round, or equal.
        let (x, _, _) = brent_counted(|x| (x - 0.4).powi(2), 1.0, 0.0);
        assert!((x - 0.4).abs() < 1e-5, "{x}");
        let (x, fx, calls) = brent_counted(|x| x * x, 0.25, 0.25);
        assert!(x == 0.25 && fx == 0.0625 && calls == 1, "{x} {fx} {calls}");
    }

    #[test]
    fn the_model_of_a_quadratic_is_the_quadratic() {
        let f = valley([0.05, 0.01]);
        let q = Quadratic::of(&f, [0.03, 0.004], [0.002, 0.0005]);
        for x in [[0.0, 0.0], [0.1, 0.02], [0.05, 0.01]] {
            assert!((q.at(x) - f(x)).abs() < 1e-6 * f(x), "{x:?}");
        }
        let inv = q.inverse_hessian().unwrap();
        // H·H⁻¹ = I.
        let h = q.hessian;
        let product = |i: usize, j: usize| h[i][0] * inv[0][j] + h[i][1] * inv[1][j];
        for (i, j) in [(0, 0), (0, 1), (1, 0), (1, 1)] {
            let identity = if i == j { 1.0 } else { 0.0 };
            assert!(
                (product(i, j) - identity).abs() < 1e-6,
                "{i}{j}: {}",
                product(i, j)
            );
        }
    }

    #[test]
    fn newton_finds_a_minimum_inside_and_on_each_edge() {
        let (lo, hi, h) = ([0.0, 0.0], [1.0, 0.04], [0.002, 0.0005]);
        // Inside, from far off along the valley.
        let f = valley([0.05, 0.012]);
        let (x, q) = newton_on_box(&f, [0.3, 0.0], lo, hi, h).unwrap();
        assert!(
            (x[0] - 0.05).abs() < 1e-6 && (x[1] - 0.012).abs() < 1e-7,
            "{x:?}"
        );
        assert!(q.inverse_hessian().is_some());
        // Beyond the k = 0 edge: the least value on it.
        let f = valley([-0.02, 0.005]);
        let (x, _) = newton_on_box(&f, [0.1, 0.02], lo, hi, h).unwrap();
        // On k = 0, a = 1 and a² + b² + 2ρab is least at b = −ρ.
        let on_edge = 0.005 - 0.97 * 0.002;
        assert!(
            x[0] == 0.0 && (x[1] - on_edge).abs() < 1e-8,
            "{x:?} vs {on_edge}"
        );
        // Beyond both: the corner.
        let f = |x: [f64; 2]| (x[0] + 0.1).powi(2) + (x[1] + 0.01).powi(2);
        let (x, _) = newton_on_box(&f, [0.5, 0.02], lo, hi, h).unwrap();
        assert_eq!(x, [0.0, 0.0]);
        // A function undefined at the start has no minimum.
        assert!(newton_on_box(&|_| f64::NAN, [0.5, 0.02], lo, hi, h).is_none());
    }

    #[test]
    fn a_non_convex_model_still_steps_downhill() {
        // A saddle: the box's least corner or edge.
        let f = |x: [f64; 2]| (x[0] - 0.5).powi(2) - (x[1] - 0.02).powi(2) * 100.0;
        let (x, _) =
            newton_on_box(&f, [0.2, 0.02], [0.0, 0.0], [1.0, 0.04], [0.01, 0.001]).unwrap();
        assert!(
            (x[0] - 0.5).abs() < 1e-6 && (x[1] == 0.0 || x[1] == 0.04),
            "{x:?}"
        );
    }
}
