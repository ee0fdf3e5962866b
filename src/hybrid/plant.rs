//! The plant as a hybrid system (HyEQ style: flow map f, jump map g, flow set C, jump set D).
//!
//! One model covers every system of the paper: d position coordinates q with a diagonal inertia
//! B, a linear spring force −Kq and a constant force u (eqs. 5, 18, 21), moving in the domain
//! cut out by straight constraints cᵀq + c₀ ≤ 0.
//!
//! - A point mass in a plane domain bounded by M lines (eqs. 5, 21): d = 2, K = 0, one constraint
//!   per line with c = Jᵀ = [sin α, −cos α]ᵀ.
//! - N point masses coupled by springs (eq. 18): d = 2N, one constraint per mass and line, with J
//!   placed at that mass's coordinates.
//! - The hopping robot of Example 4: d = 2 (body and foot heights), ground −q₂ ≤ 0.
//!
//! The jump map is eq. (3), the kinetic-metric impact law
//! v⁺ = Z v⁻, Z = I − (1 + r) B⁻¹cᵀc / (cB⁻¹cᵀ), which for a planar mass and one line is E(s, c, r)
//! of eq. (4) applied to that mass alone (eqs. 5b, 18b, 21b).

use nalgebra::{DMatrix, DVector};

/// One straight constraint cᵀq + c₀ ≤ 0 with its restitution coefficient.
#[derive(Debug, Clone)]
pub struct Constraint {
    /// The gradient c (the row J of the paper, placed at the coordinates it acts on).
    pub normal: DVector<f64>,
    /// The offset c₀ (f₀ in the paper).
    pub offset: f64,
    /// The restitution coefficient r ∈ (0, 1].
    pub restitution: f64,
    /// The angle α of the line for a planar mass (J = [sin α, −cos α]); None for other constraints.
    pub alpha_rad: Option<f64>,
    /// Which planar mass the constraint acts on, if it acts on one (index into the masses).
    pub mass: Option<usize>,
    /// Name for tables and figures ("line1", "mass2", "ground").
    pub name: String,
}

impl Constraint {
    /// The line J q + f₀ ≤ 0 with J = [sin α, −cos α] acting on planar mass `mass` of `n_masses`.
    pub fn line(
        alpha_rad: f64,
        offset: f64,
        restitution: f64,
        mass: usize,
        n_masses: usize,
        name: &str,
    ) -> Self {
        let mut normal = DVector::zeros(2 * n_masses);
        normal[2 * mass] = alpha_rad.sin();
        normal[2 * mass + 1] = -alpha_rad.cos();
        Constraint {
            normal,
            offset,
            restitution,
            alpha_rad: Some(alpha_rad),
            mass: Some(mass),
            name: name.to_string(),
        }
    }

    /// f(q) = cᵀq + c₀: negative inside the domain, zero on the boundary.
    pub fn value(&self, q: &DVector<f64>) -> f64 {
        self.normal.dot(q) + self.offset
    }

    /// The signed distance of q from the boundary (positive outside), in metres.
    pub fn distance(&self, q: &DVector<f64>) -> f64 {
        self.value(q) / self.normal.norm()
    }
}

/// The linear mechanical plant: B q̈ + K q = u between impacts, eq. (3) at impacts.
#[derive(Debug, Clone)]
pub struct LinearPlant {
    /// Diagonal of the inertia matrix B (kg), one entry per coordinate.
    pub mass: DVector<f64>,
    /// Stiffness K (N/m), d × d; zero for a free point mass.
    pub stiffness: DMatrix<f64>,
    /// Constant force u (N), one entry per coordinate.
    pub force: DVector<f64>,
    /// The constraints bounding the domain.
    pub constraints: Vec<Constraint>,
    /// Names of the coordinates for tables ("q1", "m2_q1", …).
    pub coord_names: Vec<String>,
    /// Number of planar masses (coordinates come in pairs); 0 when the coordinates are not planar.
    pub planar_masses: usize,
}

/// A plant state x = (q, v).
#[derive(Debug, Clone, PartialEq)]
pub struct State {
    pub q: DVector<f64>,
    pub v: DVector<f64>,
}

impl LinearPlant {
    /// Number of position coordinates d.
    pub fn dim(&self) -> usize {
        self.mass.len()
    }

    /// True when K = 0, so that the flow has a closed form (a parabola).
    pub fn is_free(&self) -> bool {
        self.stiffness.iter().all(|k| *k == 0.0)
    }

    /// The model acceleration a(q) = −B⁻¹K q + B⁻¹u as the pair (−B⁻¹K, B⁻¹u).
    pub fn accel_model(&self) -> (DMatrix<f64>, DVector<f64>) {
        let d = self.dim();
        let mut m = DMatrix::zeros(d, d);
        for i in 0..d {
            for j in 0..d {
                m[(i, j)] = -self.stiffness[(i, j)] / self.mass[i];
            }
        }
        let a0 = self.force.component_div(&self.mass);
        (m, a0)
    }

    /// The flow map f(x) = (v, −B⁻¹K q + B⁻¹u).
    pub fn flow_map(&self, x: &State) -> State {
        let (m, a0) = self.accel_model();
        State {
            q: x.v.clone(),
            v: &m * &x.q + a0,
        }
    }

    /// The jump map g of eq. (3) for constraint `k`: q⁺ = q⁻, v⁺ = Z(r_k) v⁻.
    pub fn jump_map(&self, x: &State, k: usize) -> State {
        let c = &self.constraints[k];
        let binv_c = c.normal.component_div(&self.mass);
        let denom = c.normal.dot(&binv_c);
        let cv = c.normal.dot(&x.v);
        State {
            q: x.q.clone(),
            v: &x.v - binv_c * ((1.0 + c.restitution) * cv / denom),
        }
    }

    /// The generator of the flow: d/dt [q; v; 1] = A [q; v; 1], a (2d+1)-square matrix.
    pub fn augmented_flow_matrix(&self) -> DMatrix<f64> {
        let d = self.dim();
        let (m, a0) = self.accel_model();
        let mut a = DMatrix::zeros(2 * d + 1, 2 * d + 1);
        for i in 0..d {
            a[(i, d + i)] = 1.0;
            for j in 0..d {
                a[(d + i, j)] = m[(i, j)];
            }
            a[(d + i, 2 * d)] = a0[i];
        }
        a
    }

    /// The exact flow over `dt` seconds from `x`: closed form when K = 0, matrix exponential else.
    pub fn flow(&self, x: &State, dt: f64) -> State {
        if self.is_free() {
            let a = self.force.component_div(&self.mass);
            State {
                q: &x.q + &x.v * dt + &a * (0.5 * dt * dt),
                v: &x.v + a * dt,
            }
        } else {
            self.apply_transition(&(self.augmented_flow_matrix() * dt).exp(), x)
        }
    }

    /// Applies a transition matrix exp(A dt) of [`Self::augmented_flow_matrix`] to a state.
    pub fn apply_transition(&self, phi: &DMatrix<f64>, x: &State) -> State {
        let d = self.dim();
        let mut z = DVector::zeros(2 * d + 1);
        z.rows_mut(0, d).copy_from(&x.q);
        z.rows_mut(d, d).copy_from(&x.v);
        z[2 * d] = 1.0;
        let z = phi * z;
        State {
            q: z.rows(0, d).into_owned(),
            v: z.rows(d, d).into_owned(),
        }
    }

    /// The largest distance (m) by which q lies outside the domain (≤ 0 inside).
    pub fn violation(&self, q: &DVector<f64>) -> f64 {
        self.constraints
            .iter()
            .map(|c| c.distance(q))
            .fold(f64::NEG_INFINITY, f64::max)
    }

    /// The fastest natural angular frequency (rad/s) of the spring system, 0 when free.
    pub fn max_angular_frequency(&self) -> f64 {
        if self.is_free() {
            return 0.0;
        }
        let (m, _) = self.accel_model();
        // Eigenvalues of −B⁻¹K are −ω²; B⁻¹K is similar to a symmetric matrix, so they are real.
        let ev = m.complex_eigenvalues();
        ev.iter().map(|l| l.norm().sqrt()).fold(0.0, f64::max)
    }
}
