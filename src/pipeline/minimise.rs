//! Minima of the analysis's least-squares profiles: one parameter by golden section, two on a
//! box by Newton steps on a quadratic model. The profiles (the flights' residual sum of squares
//! against the drag k and the readout τ) are smooth and nearly quadratic, since both parameters
//! bend the flights by a small amount linear in themselves; each evaluation fits every flight, so
//! the methods count evaluations.

/// Golden-section minimum of `f` on [lo, hi].
pub(crate) fn golden(f: &dyn Fn(f64) -> f64, mut lo: f64, mut hi: f64) -> f64 {
    let ratio = (5f64.sqrt() - 1.0) / 2.0;
    let mut a = hi - ratio * (hi - lo);
    let mut b = lo + ratio * (hi - lo);
    let (mut fa, mut fb) = (f(a), f(b));
    for _ in 0..40 {
        if fa < fb {
            hi = b;
            b = a;
            fb = fa;
            a = hi - ratio * (hi - lo);
            fa = f(a);
        } else {
            lo = a;
            a = b;
            fa = fb;
            b = lo + ratio * (hi - lo);
            fb = f(b);
        }
        if hi - lo < 1e-5 * (1.0 + hi) {
            break;
        }
    }
    0.5 * (lo + hi)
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
