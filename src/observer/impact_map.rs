//! The impact-map formulas of Section III: E(s, c, r) (eq. 4), the estimate Ē(v⁻, v⁺) of Z,
//! the restitution coefficient (7a) and the line angle (8), with the corrections of ERRATA E1–E3.
//!
//! Notation (ERRATA): n = Jᵀ = [sin α, −cos α]ᵀ, Δ = v⁻ − v⁺, D = (v⁻)ᵀΔ.

use nalgebra::{Matrix2, Vector2};

/// E(s, c, r) of eq. (4): the impact matrix Z of a line with J = [s, −c] (s = sin α, c = cos α).
pub fn impact_matrix(alpha_rad: f64, r: f64) -> Matrix2<f64> {
    let (s, c) = alpha_rad.sin_cos();
    Matrix2::new(
        1.0 - (r + 1.0) * s * s,
        (r + 1.0) * s * c,
        (r + 1.0) * s * c,
        1.0 - (r + 1.0) * c * c,
    )
}

/// Relative size of D against |v⁻|² below which an impact carries no information (v⁺ ≈ v⁻).
pub const DEGENERATE_RATIO: f64 = 1e-12;

fn denominator(v_minus: &Vector2<f64>, v_plus: &Vector2<f64>) -> Option<f64> {
    let d = v_minus.dot(&(v_minus - v_plus));
    let scale = v_minus.norm_squared().max(v_plus.norm_squared());
    (scale > 0.0 && d.abs() > DEGENERATE_RATIO * scale).then_some(d)
}

/// Ē(v⁻, v⁺): the estimate of Z from a pre- and a post-impact velocity (Section III, after eq. 8),
/// with the sign of ē₂₂ corrected (ERRATA E2): E = I − ΔΔᵀ/D, entrywise
/// E₁₁ = (v₁⁺Δ₁ + v₂⁻Δ₂)/D, E₁₂ = E₂₁ = −Δ₁Δ₂/D, E₂₂ = (v₁⁻Δ₁ + v₂⁺Δ₂)/D, each saturated to
/// [−1, 1] as in the paper. None when the pair is degenerate (D ≈ 0, Remark 7).
pub fn e_bar(v_minus: &Vector2<f64>, v_plus: &Vector2<f64>) -> Option<Matrix2<f64>> {
    let d = denominator(v_minus, v_plus)?;
    let delta = v_minus - v_plus;
    let sat = |x: f64| x.clamp(-1.0, 1.0);
    let e11 = sat((v_plus[0] * delta[0] + v_minus[1] * delta[1]) / d);
    let e12 = sat(-delta[0] * delta[1] / d);
    let e22 = sat((v_minus[0] * delta[0] + v_plus[1] * delta[1]) / d);
    Some(Matrix2::new(e11, e12, e12, e22))
}

/// The restitution coefficient of eq. (7a) (and (11ae) with ERRATA E3, where w = v̂(t_{i−1}⁻) is
/// v⁻ and ν̂(t) is v⁺): r = ((v⁺)ᵀv⁺ − (v⁻)ᵀv⁺) / ((v⁻)ᵀv⁻ − (v⁻)ᵀv⁺). None when degenerate.
pub fn restitution(v_minus: &Vector2<f64>, v_plus: &Vector2<f64>) -> Option<f64> {
    let d = denominator(v_minus, v_plus)?;
    Some((v_plus.dot(v_plus) - v_minus.dot(v_plus)) / d)
}

/// The line angle of eq. (8) corrected by ERRATA E1: α = atan2(v₁⁻ − v₁⁺, v₂⁺ − v₂⁻), reported
/// modulo π in [−π/2, π/2) as in the paper's figures. None when degenerate.
pub fn line_angle(v_minus: &Vector2<f64>, v_plus: &Vector2<f64>) -> Option<f64> {
    denominator(v_minus, v_plus)?;
    Some(wrap_half_turn(
        (v_minus[0] - v_plus[0]).atan2(v_plus[1] - v_minus[1]),
    ))
}

/// An angle reduced modulo π to [−π/2, π/2).
pub fn wrap_half_turn(a: f64) -> f64 {
    let pi = std::f64::consts::PI;
    let w = (a + 0.5 * pi).rem_euclid(pi) - 0.5 * pi;
    if w >= 0.5 * pi {
        w - pi
    } else {
        w
    }
}

/// The default estimate of Z before a line has been seen: diag(1, −1), α = 0, r = 1 (Remark 3).
pub fn default_impact_matrix() -> Matrix2<f64> {
    Matrix2::new(1.0, 0.0, 0.0, -1.0)
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::f64::consts::PI;

    #[test]
    fn lemma1_recovers_r_and_alpha_for_many_lines() {
        for &alpha in &[0.0, PI / 6.0, -PI / 3.0, 1.0, -1.4] {
            for &r in &[0.3, 0.8, 1.0] {
                let z = impact_matrix(alpha, r);
                let n = Vector2::new(alpha.sin(), -alpha.cos());
                // An incoming velocity with a positive normal component (J v⁻ > 0).
                let v_minus = n * 2.0 + Vector2::new(alpha.cos(), alpha.sin()) * 0.7;
                let v_plus = z * v_minus;
                assert!((restitution(&v_minus, &v_plus).unwrap() - r).abs() < 1e-12);
                let a = line_angle(&v_minus, &v_plus).unwrap();
                assert!(
                    wrap_half_turn(a - alpha).abs() < 1e-12,
                    "alpha {alpha} gave {a}"
                );
                let e = e_bar(&v_minus, &v_plus).unwrap();
                assert!((e - z).amax() < 1e-12);
            }
        }
    }

    #[test]
    fn printed_eq8_would_give_minus_alpha() {
        // ERRATA E1: the printed atan2(v1⁻ − v1⁺, v2⁻ − v2⁺) reports −π/6 for Example 1's line.
        let alpha = PI / 6.0;
        let z = impact_matrix(alpha, 0.9);
        let v_minus = Vector2::new(0.3, -2.0);
        let v_plus = z * v_minus;
        let printed = wrap_half_turn((v_minus[0] - v_plus[0]).atan2(v_minus[1] - v_plus[1]));
        assert!((printed + alpha).abs() < 1e-12);
        assert!((line_angle(&v_minus, &v_plus).unwrap() - alpha).abs() < 1e-12);
    }

    #[test]
    fn degenerate_pairs_give_none() {
        let v = Vector2::new(1.0, -2.0);
        assert!(e_bar(&v, &v).is_none());
        assert!(restitution(&Vector2::zeros(), &Vector2::zeros()).is_none());
        assert!(line_angle(&v, &v).is_none());
    }

    #[test]
    fn wrap_half_turn_range() {
        for k in -20..20 {
            let a = k as f64 * 0.37;
            let w = wrap_half_turn(a);
            assert!((-PI / 2.0..PI / 2.0).contains(&w));
            let turns = (a - w) / PI;
            assert!((turns - turns.round()).abs() < 1e-9);
        }
    }
}
