//! Johnson-Cook plasticity without the thermal term, on a Mie-Gruneisen pressure, with
//! Johnson-Cook damage (G.R. Johnson, W.H. Cook, 1983 and 1985).
//!
//! Flow stress: `sigma_y = (A + B eps_p^n) (1 + C ln(epsdot_p / epsdot_0))`, the rate factor
//! being 1 for `epsdot_p <= epsdot_0`. The deviatoric stress is hypoelastic (shear modulus G)
//! and returned radially to the flow stress; the return solves the hardening law exactly
//! (safeguarded Newton on the plastic strain increment, with the plastic strain rate of the
//! increment in the rate factor), so its error does not grow with the step. Pressure comes
//! from the equation of state, with the internal energy updated consistently (see
//! [`JohnsonCook::update`]).
//!
//! Damage: the indicator `D += d eps_p / eps_f`,
//! `eps_f = (D1 + D2 exp(D3 sigma*)) (1 + D4 ln(epsdot*))` with the triaxiality
//! `sigma* = sigma_m / sigma_vm`, **mean stress positive in tension** (`sigma_m = -p`), and
//! the rate factor 1 below the reference rate. With the constants of Al 7075-T6 the failure
//! strain turns negative below sigma* = -0.570 (deep compression under the impact point).
//! What the formula means there is a choice the reference model leaves open, and each
//! reading is a field of [`JohnsonCookDamage`] (docs/model.md compares them):
//! - no damage below `triaxiality_cutoff` (default -1/3, the cut-off of Bao and Wierzbicki,
//!   2005: no ductile fracture under higher compression);
//! - a floor on `eps_f` (`failure_strain_floor`), so that with the cut-off moved down the
//!   compressed material fails after a plastic strain of at least the floor;
//! - where `eps_f <= 0`, no damage (`NonPositiveFailureStrain::NoDamage`, the default) or
//!   failure at once (`Fails`: the formula as written);
//! - the indicator as the *initiation* of a softening that spends a fracture energy over the
//!   element's length before the element is deleted ([`DamageEvolution`], the crack band).

use super::elastic::stress_work;
use super::{MaterialInput, MieGruneisen, Moduli, SolidMaterial};
use crate::components::MaterialState;
use crate::math::SymTensor;

/// Johnson-Cook damage constants; a scene material's `damage: (d1, d2, d3, d4, ..)`.
#[derive(Clone, Copy, Debug, PartialEq, serde::Deserialize, serde::Serialize)]
#[serde(deny_unknown_fields)]
pub struct JohnsonCookDamage {
    /// D1 of the failure strain `eps_f = (D1 + D2 exp(D3 triaxiality)) (1 + D4 ln(rate/reference rate))`.
    pub d1: f64,
    /// D2: the coefficient of the exponential.
    pub d2: f64,
    /// D3: the triaxiality exponent (negative for ductile metals).
    pub d3: f64,
    /// D4: the strain-rate coefficient.
    pub d4: f64,
    /// No damage accumulates while the triaxiality is below this value (default -1/3).
    #[serde(default = "default_triaxiality_cutoff")]
    pub triaxiality_cutoff: f64,
    /// Lower bound on the failure strain (default 0: none). With a floor, compressed
    /// material accumulates damage at the floor's rate instead of at a failure strain that
    /// tends to zero and turns negative (LS-DYNA's `EFMIN` of `*MAT_JOHNSON_COOK` plays this
    /// role).
    #[serde(default)]
    pub failure_strain_floor: f64,
    /// What a failure strain of zero or less means (the formula in deep compression):
    /// `NoDamage` (default) or `Fails`.
    #[serde(default)]
    pub nonpositive_failure_strain: NonPositiveFailureStrain,
    /// Softening after the damage initiates (default none: the element is deleted when the
    /// Johnson-Cook indicator reaches 1).
    #[serde(default)]
    pub evolution: Option<DamageEvolution>,
}

/// What the Johnson-Cook failure strain means where the formula gives zero or less (with
/// the Al 7075-T6 constants: below a triaxiality of -0.570).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, serde::Deserialize, serde::Serialize)]
pub enum NonPositiveFailureStrain {
    /// No damage accumulates there (the formula has no failure to offer).
    #[default]
    NoDamage,
    /// The formula read as written: the material fails at once (the indicator is set to 1).
    Fails,
}

/// Damage evolution after initiation: the crack band of Hillerborg, Modeer and Petersson
/// (1976) and Bazant and Oh (1983), in the form of the ductile damage evolution of the
/// commercial codes (Abaqus' "damage evolution for ductile metals"). Once the Johnson-Cook
/// indicator reaches 1 the stress is `(1 - omega)` times the undamaged one, and `omega`
/// grows with the undamaged plastic work per unit crack area, `dw = L sigma_y d eps_p` with
/// `L` the element's length (the cube root of its initial volume):
/// `d omega = dw / (2 G_f)`. The dissipated plastic work per unit crack area,
/// `int (1 - omega) dw`, is then `G_f` exactly at `omega = 1`, for any hardening and any
/// element size; for a constant flow stress it is Abaqus' linear softening over the plastic
/// displacement `u_f = 2 G_f / sigma_y`. The element is deleted at `omega = 1`.
#[derive(Clone, Copy, Debug, PartialEq, serde::Deserialize, serde::Serialize)]
#[serde(deny_unknown_fields)]
pub struct DamageEvolution {
    /// `G_f`: plastic work per unit crack area from initiation to full damage (J/m^2).
    #[serde(rename = "fracture_energy")]
    pub fracture_energy_j_m2: f64,
}

impl DamageEvolution {
    /// The softening after an undamaged plastic work increment `dw_j_m3` (per unit initial
    /// volume) in an element of length `length_m`, from `omega_old`, capped at 1; and the
    /// plastic work per unit initial volume that the damaged stress dissipates over it,
    /// `(1 - omega_mid) dw` on the part of `dw` that reaches the cap (trapezoidal in omega,
    /// exact for the linear law).
    pub fn soften(&self, omega_old: f64, dw_j_m3: f64, length_m: f64) -> (f64, f64) {
        let work_to_full = 2.0 * self.fracture_energy_j_m2 / length_m;
        let omega_new = (omega_old + dw_j_m3 / work_to_full).min(1.0);
        let dw_used = (omega_new - omega_old) * work_to_full;
        (omega_new, (1.0 - 0.5 * (omega_old + omega_new)) * dw_used)
    }
}

/// Bao and Wierzbicki's (2005) cut-off: no ductile fracture below a triaxiality of -1/3.
fn default_triaxiality_cutoff() -> f64 {
    -1.0 / 3.0
}

impl JohnsonCookDamage {
    /// Failure strain at triaxiality `sigma_star` (mean stress positive in tension) and
    /// dimensionless plastic strain rate `rate_star = epsdot_p / epsdot_0`.
    pub fn failure_strain(&self, sigma_star: f64, rate_star: f64) -> f64 {
        (self.d1 + self.d2 * (self.d3 * sigma_star).exp())
            * (1.0 + self.d4 * rate_star.max(1.0).ln())
    }

    /// The indicator after a plastic strain increment `d_eps` at `triaxiality` and
    /// `rate_star`, from `indicator`: `+ d_eps / max(eps_f, floor)` at or above the cut-off,
    /// unchanged below it; where the failure strain is zero or less, unchanged
    /// (`NoDamage`) or at least 1 (`Fails`).
    pub fn advance(&self, indicator: f64, d_eps: f64, triaxiality: f64, rate_star: f64) -> f64 {
        if triaxiality < self.triaxiality_cutoff {
            return indicator;
        }
        let eps_f = self
            .failure_strain(triaxiality, rate_star)
            .max(self.failure_strain_floor);
        if eps_f > 0.0 {
            indicator + d_eps / eps_f
        } else {
            match self.nonpositive_failure_strain {
                NonPositiveFailureStrain::NoDamage => indicator,
                NonPositiveFailureStrain::Fails => indicator.max(1.0),
            }
        }
    }
}

/// Johnson-Cook strength on a Mie-Gruneisen equation of state; a scene's
/// `JohnsonCook(density, shear_modulus, yield_stress, hardening, hardening_exponent,
/// strain_rate_coefficient, reference_strain_rate, eos, damage)` material.
#[derive(Clone, Copy, Debug, PartialEq, serde::Deserialize, serde::Serialize)]
#[serde(deny_unknown_fields)]
pub struct JohnsonCook {
    /// kg/m^3
    #[serde(rename = "density")]
    pub density_kg_m3: f64,
    /// G (Pa)
    #[serde(rename = "shear_modulus")]
    pub shear_modulus_pa: f64,
    /// A: initial yield stress (Pa).
    #[serde(rename = "yield_stress")]
    pub yield_stress_pa: f64,
    /// B: hardening modulus (Pa).
    #[serde(rename = "hardening")]
    pub hardening_pa: f64,
    /// n: hardening exponent.
    pub hardening_exponent: f64,
    /// C: strain-rate coefficient.
    pub strain_rate_coefficient: f64,
    /// Reference strain rate (1/s).
    pub reference_strain_rate: f64,
    /// The pressure; in a scene `eos: MieGruneisen(..)`, the one solid EOS kerf has.
    #[serde(with = "solid_eos")]
    pub eos: MieGruneisen,
    #[serde(default)]
    /// Damage and failure (`None`: the material never fails).
    pub damage: Option<JohnsonCookDamage>,
}

/// A solid's equation of state as the scene file names it: a variant per law (one so far).
mod solid_eos {
    use super::MieGruneisen;
    use serde::{Deserialize, Deserializer, Serialize, Serializer};

    #[derive(Deserialize, Serialize)]
    enum Eos {
        MieGruneisen(MieGruneisen),
    }

    pub fn deserialize<'de, D: Deserializer<'de>>(d: D) -> Result<MieGruneisen, D::Error> {
        let Eos::MieGruneisen(m) = Eos::deserialize(d)?;
        Ok(m)
    }

    pub fn serialize<S: Serializer>(m: &MieGruneisen, s: S) -> Result<S::Ok, S::Error> {
        Eos::MieGruneisen(*m).serialize(s)
    }
}

impl JohnsonCook {
    /// The rate factor `1 + C ln(rate / rate0)`, 1 at and below the reference rate.
    pub fn rate_factor(&self, plastic_strain_rate: f64) -> f64 {
        let r = plastic_strain_rate / self.reference_strain_rate;
        if r > 1.0 {
            1.0 + self.strain_rate_coefficient * r.ln()
        } else {
            1.0
        }
    }

    /// Flow stress (Pa) at equivalent plastic strain `eps_p` and plastic strain rate.
    pub fn flow_stress(&self, eps_p: f64, plastic_strain_rate: f64) -> f64 {
        (self.yield_stress_pa + self.hardening_pa * eps_p.max(0.0).powf(self.hardening_exponent))
            * self.rate_factor(plastic_strain_rate)
    }

    /// Flow stress after a plastic strain increment `d` over `dt` (rate `d / dt`), and its
    /// derivative with respect to `d`, sharing one power and one logarithm.
    fn flow_and_slope(&self, eps_p: f64, d: f64, dt: f64) -> (f64, f64) {
        let eps = (eps_p + d).max(0.0);
        let eps_n = eps.powf(self.hardening_exponent);
        let strength = self.yield_stress_pa + self.hardening_pa * eps_n;
        let r = d / (dt * self.reference_strain_rate);
        let (factor, dfactor) = if r > 1.0 {
            (
                1.0 + self.strain_rate_coefficient * r.ln(),
                self.strain_rate_coefficient / d,
            )
        } else {
            (1.0, 0.0)
        };
        let dstrength = if eps > 0.0 {
            self.hardening_pa * self.hardening_exponent * eps_n / eps
        } else {
            f64::INFINITY
        };
        (strength * factor, dstrength * factor + strength * dfactor)
    }
}

/// The plastic strain increment of a radial return: the root of
/// `q_trial - 3 G d - sigma_y(eps_p + d, d / dt) = 0` on `[0, q_trial / 3G]`, by Newton's
/// method kept inside a shrinking bracket (bisection when a Newton step leaves it), to a
/// relative residual of 1e-12. `sigma_y` grows with `d`, so the root is unique. `guess` (the
/// previous step's increment, say) starts the iteration; steady flow then converges in one
/// or two steps.
pub fn radial_return(
    jc: &JohnsonCook,
    q_trial: f64,
    eps_p: f64,
    dt: f64,
    guess: Option<f64>,
) -> f64 {
    let three_g = 3.0 * jc.shear_modulus_pa;
    let (mut lo, mut hi) = (0.0, q_trial / three_g);
    let tolerance = 1e-12 * q_trial;
    // Without a guess: the rate-free elastic-perfectly-plastic increment.
    let mut d = guess
        .filter(|g| *g > 0.0 && *g < hi)
        .unwrap_or_else(|| ((q_trial - jc.flow_stress(eps_p, 0.0)) / three_g).clamp(lo, hi));
    for _ in 0..200 {
        let (sigma_y, dsigma_y) = jc.flow_and_slope(eps_p, d, dt);
        let r = q_trial - three_g * d - sigma_y;
        if r.abs() <= tolerance {
            return d;
        }
        if r > 0.0 {
            lo = d;
        } else {
            hi = d;
        }
        let slope = three_g + dsigma_y;
        let newton = d + r / slope;
        d = if newton > lo && newton < hi && slope.is_finite() {
            newton
        } else {
            0.5 * (lo + hi)
        };
        if hi - lo <= 1e-15 * hi.max(1e-300) {
            return d;
        }
    }
    d
}

impl SolidMaterial for JohnsonCook {
    fn model(&self) -> &'static str {
        "johnson_cook"
    }

    fn reference_density(&self) -> f64 {
        self.density_kg_m3
    }

    /// One increment, as a pipeline: the undamaged deviatoric trial stress and its radial
    /// return, the softening of an initiated element, the pressure and internal energy from
    /// the equation of state, then the damage indicator. With `dJ = J - J_old`, the
    /// deviatoric work `W` (trapezoidal) and `p = A + B E`:
    /// `E' = E + W - (p + p')/2 dJ - q dJ`, which is linear in the new pressure p' and solved
    /// exactly: `p' = (A + B (E + W - p dJ/2 - q dJ)) / (1 + B dJ/2)`.
    fn update(
        &self,
        stress: &mut SymTensor,
        energy: &mut f64,
        state: &mut MaterialState,
        input: &MaterialInput,
    ) {
        let softening = self.softening(state);
        let omega_old = softening.map_or(0.0, |(_, omega)| omega);
        let p_old = stress.pressure();
        let s_old = stress.deviator();
        let (s_undamaged, sigma_y, d_eps) =
            self.deviatoric_return(&undamaged(&s_old, omega_old), state, input);
        let omega_new = match softening {
            Some((evolution, omega)) => soften(&evolution, omega, sigma_y, d_eps, state, input),
            None => {
                state.plastic_work_j_m3 += input.relative_volume * sigma_y * d_eps;
                0.0
            }
        };
        let s_new = damaged(&s_undamaged, omega_new);
        let p_new = self.pressure_and_energy(energy, p_old, &s_old, &s_new, omega_new, input);
        *stress = s_new.add_isotropic(-p_new);
        self.accumulate_damage(state, &s_new, p_new, d_eps);
    }

    fn moduli(&self, stress: &SymTensor, input: &MaterialInput) -> Moduli {
        let mu = 1.0 / input.relative_volume - 1.0;
        // The energy enters only through the small `a E` term; a = 0 for the reference
        // materials, and a positive pressure-based estimate keeps the modulus conservative.
        let p = stress.pressure();
        Moduli {
            bulk_pa: self.eos.bulk_modulus(self.density_kg_m3, mu, 0.0, p),
            shear_pa: self.shear_modulus_pa,
        }
    }

    fn has_damage(&self) -> bool {
        self.damage.is_some()
    }
}

impl JohnsonCook {
    /// The damage evolution and the softening `omega` reached, once the element's damage
    /// has initiated; `None` before (or without evolution).
    fn softening(&self, state: &MaterialState) -> Option<(DamageEvolution, f64)> {
        let evolution = self.damage?.evolution?;
        (state.damage_initiation >= 1.0).then_some((evolution, state.damage))
    }

    /// The hypoelastic trial deviator from the undamaged `s_old` and its radial return onto
    /// the flow stress: the undamaged deviator reached, the flow stress (0 while elastic) and
    /// the plastic strain increment; advances the plastic strain and its rate.
    fn deviatoric_return(
        &self,
        s_old: &SymTensor,
        state: &mut MaterialState,
        input: &MaterialInput,
    ) -> (SymTensor, f64, f64) {
        let dt = input.dt;
        let g = self.shear_modulus_pa;
        let d_dev = input.rate_of_deformation.deviator();
        let s_trial = s_old.add(&d_dev.scale(2.0 * g * dt));
        let q_trial = (1.5 * s_trial.ddot(&s_trial)).sqrt();
        let mut s_new = s_trial;
        let (mut sigma_y, mut d_eps) = (0.0, 0.0);
        if dt > 0.0 && q_trial > self.flow_stress(state.equivalent_plastic_strain, 0.0) {
            let previous = state.plastic_strain_rate * dt;
            d_eps = radial_return(
                self,
                q_trial,
                state.equivalent_plastic_strain,
                dt,
                (previous > 0.0).then_some(previous),
            );
            sigma_y = q_trial - 3.0 * g * d_eps;
            s_new = s_trial.scale(sigma_y / q_trial);
        }
        state.plastic_strain_rate = if dt > 0.0 { d_eps / dt } else { 0.0 };
        state.equivalent_plastic_strain += d_eps;
        (s_new, sigma_y, d_eps)
    }

    /// The new pressure from the equation of state and the internal energy it closes (the
    /// update's energy equation above). A softened element carries `1 - omega` of a tensile
    /// pressure and all of a compressive one (a crack opens, it does not interpenetrate):
    /// `p' = f (A + B (..)) / (1 + f B dJ/2)` with `f = 1 - omega` where `p' < 0`.
    fn pressure_and_energy(
        &self,
        energy: &mut f64,
        p_old: f64,
        s_old: &SymTensor,
        s_new: &SymTensor,
        omega: f64,
        input: &MaterialInput,
    ) -> f64 {
        let w_dev = stress_work(
            s_old,
            s_new,
            &MaterialInput {
                bulk_viscosity_pa: 0.0,
                ..*input
            },
        );
        let mu = 1.0 / input.relative_volume - 1.0;
        let (a, b) = self.eos.coefficients(self.density_kg_m3, mu);
        let dj = input.relative_volume - input.relative_volume_old;
        let q = input.bulk_viscosity_pa;
        let work = a + b * (*energy + w_dev - 0.5 * p_old * dj - q * dj);
        let mut p_new = work / (1.0 + 0.5 * b * dj);
        if omega > 0.0 && p_new < 0.0 {
            let f = 1.0 - omega;
            p_new = f * work / (1.0 + 0.5 * f * b * dj);
        }
        *energy += w_dev - 0.5 * (p_old + p_new) * dj - q * dj;
        p_new
    }

    /// Advances the Johnson-Cook indicator over a plastic increment at the triaxiality of the
    /// stress reached: the damage itself without evolution, the initiation indicator (until
    /// it reaches 1) with it.
    fn accumulate_damage(&self, state: &mut MaterialState, s: &SymTensor, p: f64, d_eps: f64) {
        let Some(dmg) = self.damage else {
            return;
        };
        if !(d_eps > 0.0) {
            return;
        }
        let indicator = if dmg.evolution.is_some() {
            if state.damage_initiation >= 1.0 {
                return;
            }
            &mut state.damage_initiation
        } else {
            &mut state.damage
        };
        let sigma_vm = (1.5 * s.ddot(s)).sqrt();
        let triaxiality = if sigma_vm > 0.0 { -p / sigma_vm } else { 0.0 };
        let rate_star = state.plastic_strain_rate / self.reference_strain_rate;
        *indicator = dmg.advance(*indicator, d_eps, triaxiality, rate_star);
    }
}

/// The softening of an initiated element over a plastic increment: `omega` from the
/// undamaged plastic work `J sigma_y d_eps` over the element's length, the plastic work the
/// damaged stress dissipates booked. Returns the new `omega`.
fn soften(
    evolution: &DamageEvolution,
    omega_old: f64,
    sigma_y: f64,
    d_eps: f64,
    state: &mut MaterialState,
    input: &MaterialInput,
) -> f64 {
    let dw = input.relative_volume * sigma_y * d_eps;
    let (omega, dissipated) = evolution.soften(omega_old, dw, input.initial_volume_m3.cbrt());
    state.plastic_work_j_m3 += dissipated;
    state.damage = omega;
    omega
}

/// The undamaged deviator of a softened one (zero once fully damaged).
fn undamaged(s: &SymTensor, omega: f64) -> SymTensor {
    if omega >= 1.0 {
        SymTensor::default()
    } else if omega > 0.0 {
        s.scale(1.0 / (1.0 - omega))
    } else {
        *s
    }
}

/// The deviator carried at softening `omega`.
fn damaged(s: &SymTensor, omega: f64) -> SymTensor {
    if omega > 0.0 {
        s.scale(1.0 - omega)
    } else {
        *s
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn al7075() -> JohnsonCook {
        JohnsonCook {
            density_kg_m3: 2700.0,
            shear_modulus_pa: 26.3e9,
            yield_stress_pa: 473e6,
            hardening_pa: 210e6,
            hardening_exponent: 0.3813,
            strain_rate_coefficient: 0.033,
            reference_strain_rate: 1.0,
            eos: MieGruneisen {
                c0_m_s: 5240.0,
                s: 1.4,
                gamma0: 1.97,
                a: 0.0,
            },
            damage: Some(JohnsonCookDamage {
                d1: 0.3714,
                d2: -0.1233,
                d3: -1.9354,
                d4: 0.0101,
                triaxiality_cutoff: -1.0 / 3.0,
                failure_strain_floor: 0.0,
                nonpositive_failure_strain: NonPositiveFailureStrain::NoDamage,
                evolution: None,
            }),
        }
    }

    #[test]
    fn flow_stress_values_of_validation_s3() {
        let jc = al7075();
        assert!((jc.flow_stress(0.1, 1.0) - 560.3e6).abs() < 0.05e6);
        assert!((jc.flow_stress(0.1, 1e4) - 730.6e6).abs() < 0.05e6);
        // Below the reference rate the factor is 1.
        assert_eq!(jc.flow_stress(0.1, 1e-3), jc.flow_stress(0.1, 1.0));
    }

    #[test]
    fn return_lands_on_the_rate_dependent_flow_stress() {
        let jc = al7075();
        for (eps_p, dt) in [(0.0, 1e-8), (0.05, 1e-6), (0.2, 1e-3), (0.0, 1.0)] {
            let q_trial = 1.5e9;
            let d = radial_return(&jc, q_trial, eps_p, dt, None);
            // A warm start lands on the same root.
            let warm = radial_return(&jc, q_trial, eps_p, dt, Some(0.7 * d));
            assert!((warm - d).abs() <= 1e-9 * d);
            let residual =
                q_trial - 3.0 * jc.shear_modulus_pa * d - jc.flow_stress(eps_p + d, d / dt);
            assert!(residual.abs() < 1e-9 * q_trial, "{eps_p} {dt}: {residual}");
            assert!(d > 0.0);
        }
    }

    #[test]
    fn each_reading_of_the_failure_strain_in_compression() {
        let base = al7075().damage.unwrap();
        let (d_eps, rate) = (0.01, 1.0);
        // (b) the cut-off: nothing below -1/3, the formula above it.
        assert_eq!(base.advance(0.2, d_eps, -0.4, rate), 0.2);
        let eps_f = base.failure_strain(-0.2, rate);
        assert_eq!(base.advance(0.2, d_eps, -0.2, rate), 0.2 + d_eps / eps_f);
        // (a) the floor with the cut-off moved down: the floor's rate where eps_f < floor.
        let floor = JohnsonCookDamage {
            triaxiality_cutoff: -10.0,
            failure_strain_floor: 0.2481,
            ..base
        };
        assert_eq!(floor.advance(0.0, d_eps, -2.0, rate), d_eps / 0.2481);
        // No cut-off, no floor: eps_f <= 0 below -0.570 gives no damage or failure at once.
        let open = JohnsonCookDamage {
            triaxiality_cutoff: -1e3,
            ..base
        };
        assert_eq!(open.advance(0.3, d_eps, -2.0, rate), 0.3);
        let fails = JohnsonCookDamage {
            nonpositive_failure_strain: NonPositiveFailureStrain::Fails,
            ..open
        };
        assert_eq!(fails.advance(0.3, d_eps, -2.0, rate), 1.0);
        // Above -0.570 the formula is the formula, whichever reading.
        assert_eq!(
            fails.advance(0.3, d_eps, -0.5, rate),
            open.advance(0.3, d_eps, -0.5, rate)
        );
    }

    #[test]
    fn the_softening_spends_the_fracture_energy_over_the_element_length() {
        let evolution = DamageEvolution {
            fracture_energy_j_m2: 9e3,
        };
        for length in [15e-6, 20e-6, 40e-6] {
            // Undamaged plastic work in uneven increments until omega reaches 1.
            let (mut omega, mut dissipated, mut k) = (0.0, 0.0, 0);
            while omega < 1.0 {
                let dw = 1e6 * (1.0 + (k % 7) as f64);
                let (next, spent) = evolution.soften(omega, dw, length);
                assert!(next > omega && next <= 1.0);
                omega = next;
                dissipated += spent;
                k += 1;
            }
            // Per unit crack area: the work per volume times the band's length.
            let g = dissipated * length;
            assert!((g / 9e3 - 1.0).abs() < 1e-12, "{length}: {g}");
        }
    }

    #[test]
    fn a_softened_element_carries_less_and_its_energy_closes() {
        let jc = JohnsonCook {
            damage: Some(JohnsonCookDamage {
                evolution: Some(DamageEvolution {
                    fracture_energy_j_m2: 9e3,
                }),
                ..al7075().damage.unwrap()
            }),
            // No Gruneisen heating: at a fixed volume the plastic work would raise the
            // pressure, and with it stop the damage below the cut-off.
            eos: MieGruneisen {
                gamma0: 0.0,
                ..al7075().eos
            },
            ..al7075()
        };
        // Shear at 1e5/s: the undamaged element reaches the flow stress, initiates, softens.
        let mut stress = SymTensor::default();
        let (mut energy, mut state) = (0.0, MaterialState::default());
        let rate = SymTensor {
            xy: 1e5,
            ..Default::default()
        };
        let input = MaterialInput {
            rate_of_deformation: rate,
            dt: 1e-8,
            relative_volume: 1.0,
            relative_volume_old: 1.0,
            density: 2700.0,
            bulk_viscosity_pa: 0.0,
            initial_volume_m3: 20e-6f64.powi(3),
        };
        let (mut peak, mut work) = (0.0f64, 0.0);
        while state.damage < 1.0 {
            let old = stress;
            jc.update(&mut stress, &mut energy, &mut state, &input);
            work += 0.5 * (old.xy + stress.xy) * 2.0 * rate.xy * input.dt;
            let q = (1.5 * stress.deviator().ddot(&stress.deviator())).sqrt();
            peak = peak.max(q);
            assert!(
                state.equivalent_plastic_strain < 10.0,
                "never fully damaged: {state:?} {stress:?}"
            );
        }
        assert!(state.damage_initiation >= 1.0);
        assert_eq!(stress.deviator().ddot(&stress.deviator()), 0.0);
        assert!(peak > 473e6);
        // The stress work is the internal energy: nothing is lost in the softening.
        assert!((energy - work).abs() < 1e-9 * work, "{energy} {work}");
    }

    #[test]
    fn failure_strain_in_uniaxial_tension_and_its_sign_in_compression() {
        let dmg = al7075().damage.unwrap();
        assert!((dmg.failure_strain(1.0 / 3.0, 1.0) - 0.3067).abs() < 1e-4);
        assert!(dmg.failure_strain(-0.6, 1.0) < 0.0);
        assert!(dmg.failure_strain(-0.5, 1.0) > 0.0);
    }
}
