//! The 8-node hexahedron with one-point (uniform strain) integration and
//! Flanagan-Belytschko hourglass control: plain functions on node arrays, no World.
//!
//! Reference: D.P. Flanagan, T. Belytschko, "A uniform strain hexahedron and quadrilateral
//! with orthogonal hourglass control", IJNME 17 (1981) 679-706 (here "FB81").
//!
//! Geometry is written in the base-vector form of FB81: the trilinear map is
//! `x(xi) = a0 + a1 xi + a2 eta + a3 zeta + a4 xi eta + a5 eta zeta + a6 zeta xi + a7 xi eta zeta`
//! with `a_k = 1/8 sum_I PHI[k][I] x_I`. Integrating `det J` over the parent cube exactly
//! (derived symbolically, see `docs/derivations/hex8_volume.py`) gives
//! `V = 8 [a1,a2,a3] + 8/3 ([a1,a4,a6] - [a2,a4,a5] - [a3,a5,a6])`, `[u,v,w] = u.(v x w)`.
//! FB81 eq. (15)-(16): the uniform strain gradient is `B_I = (1/V) dV/dx_I`, so the
//! derivative of that polynomial gives B in closed form at the cost of a dozen cross
//! products.

use glam::{DMat3, DVec3};

use crate::components::MaterialState;
use crate::materials::{MaterialInput, Moduli, SolidMaterial};
use crate::math::{Spin, SymTensor};

/// Parent-cube coordinates of the 8 corners in kerf's node order.
pub const NODE_XI: [[f64; 3]; 8] = [
    [-1.0, -1.0, -1.0],
    [1.0, -1.0, -1.0],
    [1.0, 1.0, -1.0],
    [-1.0, 1.0, -1.0],
    [-1.0, -1.0, 1.0],
    [1.0, -1.0, 1.0],
    [1.0, 1.0, 1.0],
    [-1.0, 1.0, 1.0],
];

/// Base vectors evaluated at the nodes, `PHI[k-1][I]` for the monomials
/// xi, eta, zeta, xi eta, eta zeta, zeta xi, xi eta zeta. The last four are the hourglass
/// base vectors Gamma_alpha of FB81 eq. (41).
pub const PHI: [[f64; 8]; 7] = {
    let mut phi = [[0.0; 8]; 7];
    let mut i = 0;
    while i < 8 {
        let [x, y, z] = NODE_XI[i];
        phi[0][i] = x;
        phi[1][i] = y;
        phi[2][i] = z;
        phi[3][i] = x * y;
        phi[4][i] = y * z;
        phi[5][i] = z * x;
        phi[6][i] = x * y * z;
        i += 1;
    }
    phi
};

/// The six faces by local node index, counter-clockwise seen from outside (outward normal
/// by the right-hand rule): xi-, xi+, eta-, eta+, zeta-, zeta+.
pub const FACES: [[usize; 4]; 6] = [
    [0, 4, 7, 3],
    [1, 2, 6, 5],
    [0, 1, 5, 4],
    [3, 7, 6, 2],
    [0, 3, 2, 1],
    [4, 5, 6, 7],
];

/// Volume, uniform gradient and hourglass geometry of one hexahedron.
#[derive(Clone, Copy, Debug)]
pub struct Geometry {
    /// Volume (m^3).
    pub volume: f64,
    /// `B_I = (1/V) integral dN_I/dx dV`, FB81 eq. (16).
    pub b: [DVec3; 8],
    /// `sum_I Gamma_alpha,I x_I = 8 a_(4+alpha)`, used for the hourglass shape vectors.
    pub hourglass_coord: [DVec3; 4],
}

/// Base vectors `a_1 .. a_7` of the trilinear map.
fn base_vectors(x: &[DVec3; 8]) -> [DVec3; 7] {
    let mut a = [DVec3::ZERO; 7];
    for (k, ak) in a.iter_mut().enumerate() {
        let mut s = DVec3::ZERO;
        for (i, xi) in x.iter().enumerate() {
            s += PHI[k][i] * *xi;
        }
        *ak = 0.125 * s;
    }
    a
}

/// Exact volume of the trilinear hexahedron.
pub fn volume(x: &[DVec3; 8]) -> f64 {
    let [a1, a2, a3, a4, a5, a6, _] = base_vectors(x);
    8.0 * a1.dot(a2.cross(a3))
        + (8.0 / 3.0) * (a1.dot(a4.cross(a6)) - a2.dot(a4.cross(a5)) - a3.dot(a5.cross(a6)))
}

/// Volume and uniform strain gradient (FB81 eqs. 15-16).
pub fn geometry(x: &[DVec3; 8]) -> Geometry {
    let [a1, a2, a3, a4, a5, a6, a7] = base_vectors(x);
    let third8 = 8.0 / 3.0;
    let volume = 8.0 * a1.dot(a2.cross(a3))
        + third8 * (a1.dot(a4.cross(a6)) - a2.dot(a4.cross(a5)) - a3.dot(a5.cross(a6)));
    // dV/da_k; dV/da_7 = 0 (a7 drops out of the integral by symmetry).
    let g = [
        8.0 * a2.cross(a3) + third8 * a4.cross(a6),
        8.0 * a3.cross(a1) - third8 * a4.cross(a5),
        8.0 * a1.cross(a2) - third8 * a5.cross(a6),
        third8 * (a6.cross(a1) - a5.cross(a2)),
        -third8 * (a2.cross(a4) + a6.cross(a3)),
        third8 * (a1.cross(a4) - a3.cross(a5)),
    ];
    // dV/dx_I = sum_k dV/da_k * PHI[k][I] / 8
    let inv = if volume != 0.0 { 0.125 / volume } else { 0.0 };
    let mut b = [DVec3::ZERO; 8];
    for (i, bi) in b.iter_mut().enumerate() {
        let mut s = DVec3::ZERO;
        for (k, gk) in g.iter().enumerate() {
            s += PHI[k][i] * *gk;
        }
        *bi = s * inv;
    }
    Geometry {
        volume,
        b,
        hourglass_coord: [8.0 * a4, 8.0 * a5, 8.0 * a6, 8.0 * a7],
    }
}

/// FB81 eq. (42): hourglass shape vectors `gamma_alpha,I = Gamma_alpha,I - (Gamma_alpha . x) B_I`,
/// orthogonal to every linear velocity field, so hourglass forces do no work on rigid motion
/// or uniform strain.
pub fn hourglass_shape(geom: &Geometry) -> [[f64; 8]; 4] {
    let mut gamma = [[0.0; 8]; 4];
    for (alpha, row) in gamma.iter_mut().enumerate() {
        for (i, g) in row.iter_mut().enumerate() {
            *g = PHI[3 + alpha][i] - geom.hourglass_coord[alpha].dot(geom.b[i]);
        }
    }
    gamma
}

/// Velocity gradient `L_ij = sum_I v_iI B_jI`.
pub fn velocity_gradient(geom: &Geometry, v: &[DVec3; 8]) -> DMat3 {
    let mut l = DMat3::ZERO;
    for (vi, bi) in v.iter().zip(geom.b.iter()) {
        // column j of L gets v * B_j
        l.x_axis += *vi * bi.x;
        l.y_axis += *vi * bi.y;
        l.z_axis += *vi * bi.z;
    }
    l
}

/// Upper bound of the largest eigenvalue of `G = sum_I B_I B_I^T` (1/m^2): the smaller of
/// its trace and its largest Gershgorin row sum; and the trace itself, `B_iI B_iI`.
pub fn gradient_norms(geom: &Geometry) -> (f64, f64) {
    let (mut xx, mut yy, mut zz, mut xy, mut yz, mut zx) = (0.0, 0.0, 0.0, 0.0, 0.0, 0.0);
    for b in geom.b.iter() {
        xx += b.x * b.x;
        yy += b.y * b.y;
        zz += b.z * b.z;
        xy += b.x * b.y;
        yz += b.y * b.z;
        zx += b.z * b.x;
    }
    let rows = (xx + xy.abs() + zx.abs())
        .max(yy + xy.abs() + yz.abs())
        .max(zz + yz.abs() + zx.abs());
    let trace = xx + yy + zz;
    (rows.min(trace), trace)
}

/// Highest natural frequency bound of one element with lumped mass `rho V / 8` per node
/// (rad/s): the strain of a mode `u_I` is `sym(sum u_I B_I^T)`, so the Rayleigh quotient is at
/// most `8 lambda_max(C) lambda_max(G) / rho`. By the eigenvalue inclusion theorem (Irons 1970;
/// Hughes, "The Finite Element Method", sec. 9.2) no assembled mesh vibrates faster than its
/// fastest element, so `2 / omega` is a guaranteed stable step. For a cube of side h and
/// Poisson's ratio 0.3 it gives `0.73 h / c_d`: the free element's volumetric mode, which the
/// common `V / A_max` length (`h / c_d`) overshoots in thin, single-element structures.
pub fn max_frequency(geom: &Geometry, moduli: &Moduli, density: f64) -> f64 {
    frequency_of(gradient_norms(geom).0, moduli, density)
}

fn frequency_of(gradient_bound: f64, moduli: &Moduli, density: f64) -> f64 {
    (8.0 * moduli.max_eigenvalue() * gradient_bound / density).sqrt()
}

/// Stable time step of an element: a damped oscillator at [`max_frequency`],
/// `dt = (2/omega) (sqrt(1+xi^2) - xi)`, with the fraction of critical damping of the bulk
/// viscosity `xi = b1 - b2^2 (L/c) tr D` while compressing (Abaqus/Explicit theory manual,
/// "stability"; LS-DYNA's `L / (Q + sqrt(Q^2 + c^2))` is the same expression).
pub fn stable_time_step(
    geom: &Geometry,
    length: f64,
    moduli: &Moduli,
    density: f64,
    bulk_viscosity: &BulkViscosity,
    volumetric_rate: f64,
) -> f64 {
    let omega = max_frequency(geom, moduli, density);
    damped_step(
        omega,
        length,
        moduli,
        density,
        bulk_viscosity,
        volumetric_rate,
    )
}

fn damped_step(
    omega: f64,
    length: f64,
    moduli: &Moduli,
    density: f64,
    bulk_viscosity: &BulkViscosity,
    volumetric_rate: f64,
) -> f64 {
    let c = moduli.wave_speed(density);
    let (b1, b2) = (bulk_viscosity.linear, bulk_viscosity.quadratic);
    let xi = if volumetric_rate < 0.0 {
        b1 - b2 * b2 * (length / c) * volumetric_rate
    } else {
        0.0
    };
    (2.0 / omega) * ((1.0 + xi * xi).sqrt() - xi)
}

/// Volume over the largest face area: the length scale of the bulk viscosity (and the
/// classic time-step length of explicit codes).
pub fn characteristic_length(x: &[DVec3; 8], volume: f64) -> f64 {
    let mut max_area: f64 = 0.0;
    for f in FACES.iter() {
        // Area of a (possibly warped) quad: half the norm of the diagonals' cross product.
        let d1 = x[f[2]] - x[f[0]];
        let d2 = x[f[3]] - x[f[1]];
        max_area = max_area.max(0.5 * d1.cross(d2).length());
    }
    if max_area > 0.0 {
        volume / max_area
    } else {
        0.0
    }
}

/// Jacobian determinants at the 8 corners (for mesh quality): `det[dx/dxi]` evaluated with
/// the three edges leaving each corner.
pub fn corner_jacobians(x: &[DVec3; 8]) -> [f64; 8] {
    // For each corner: the neighbours along +xi, +eta, +zeta in parent coordinates.
    const NEIGHBOURS: [[usize; 3]; 8] = [
        [1, 3, 4],
        [0, 2, 5],
        [3, 1, 6],
        [2, 0, 7],
        [5, 7, 0],
        [4, 6, 1],
        [7, 5, 2],
        [6, 4, 3],
    ];
    let mut out = [0.0; 8];
    for i in 0..8 {
        let [a, b, c] = NEIGHBOURS[i];
        let s = NODE_XI[i];
        // Edge vectors oriented along +xi, +eta, +zeta.
        let e1 = (x[a] - x[i]) * -s[0];
        let e2 = (x[b] - x[i]) * -s[1];
        let e3 = (x[c] - x[i]) * -s[2];
        out[i] = e1.dot(e2.cross(e3));
    }
    out
}

/// Jacobian ratio: smallest corner Jacobian over the largest (1 for a parallelepiped,
/// <= 0 for an inverted or degenerate corner).
pub fn jacobian_ratio(x: &[DVec3; 8]) -> f64 {
    let j = corner_jacobians(x);
    let max = j.iter().cloned().fold(f64::MIN, f64::max);
    let min = j.iter().cloned().fold(f64::MAX, f64::min);
    if max > 0.0 { min / max } else { min.min(0.0) }
}

/// Hourglass control form (FB81 section 5). Also a scene's `hourglass.form`.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default, serde::Deserialize, serde::Serialize)]
pub enum HourglassForm {
    /// No hourglass resistance: shows the zero-energy modes (for tests and comparisons).
    Off,
    /// Forces proportional to the hourglass velocity (artificial viscosity on the modes).
    /// Damps dynamic hourglassing but cannot resist a sustained load on a zero-energy mode.
    Viscous,
    /// Forces proportional to the accumulated hourglass displacement (elastic resistance):
    /// the default, since it also holds static loads and dissipates nothing.
    #[default]
    Stiffness,
}

/// Hourglass control of a body; also a scene body's `hourglass` (a field left out takes
/// its default).
#[derive(Clone, Copy, Debug, PartialEq, serde::Deserialize, serde::Serialize)]
#[serde(default, deny_unknown_fields)]
pub struct HourglassControl {
    /// Which form of hourglass force.
    pub form: HourglassForm,
    /// Dimensionless coefficient kappa (default 0.1).
    pub coefficient: f64,
}

impl Default for HourglassControl {
    fn default() -> Self {
        Self {
            form: HourglassForm::Stiffness,
            coefficient: 0.1,
        }
    }
}

/// Bulk viscosity coefficients of the linear and quadratic terms, both active in compression
/// only (defaults 0.06 and 1.2, as Abaqus/Explicit); also a scene body's `bulk_viscosity`
/// (a field left out takes its default).
#[derive(Clone, Copy, Debug, PartialEq, serde::Deserialize, serde::Serialize)]
#[serde(default, deny_unknown_fields)]
pub struct BulkViscosity {
    /// Linear coefficient (default 0.06).
    pub linear: f64,
    /// Quadratic coefficient (default 1.2).
    pub quadratic: f64,
}

impl Default for BulkViscosity {
    fn default() -> Self {
        Self {
            linear: 0.06,
            quadratic: 1.2,
        }
    }
}

/// Numerical parameters of the element, per body.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct ElementParams {
    /// Hourglass control.
    pub hourglass: HourglassControl,
    /// Bulk viscosity.
    pub bulk_viscosity: BulkViscosity,
}

/// State an element carries from step to step.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct ElementHistory {
    /// Cauchy stress without bulk viscosity (Pa).
    pub stress: SymTensor,
    /// Accumulated (rotated) strain.
    pub strain: SymTensor,
    /// Generalised hourglass forces of the stiffness form (N), one vector per mode.
    pub hourglass_force: [DVec3; 4],
    /// Internal energy (J).
    pub internal_energy_j: f64,
    /// Work of the hourglass forces (J).
    pub hourglass_energy_j: f64,
    /// Plastic strain, its rate, damage and plastic work (the material's own state).
    pub material: MaterialState,
    /// Volume at the start of the increment (m^3).
    pub volume_old_m3: f64,
}

/// What one element update produces for the step besides its corner forces.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct ElementOutput {
    /// Volume at the end of the increment (m^3).
    pub volume_m3: f64,
    /// Stable time step of this element (s), including the bulk viscosity reduction.
    pub stable_time_step_s: f64,
    /// Kinetic energy in the hourglass velocity modes (J).
    pub hourglass_mode_energy_j: f64,
    /// Bulk viscosity pressure of this step (Pa).
    pub bulk_viscosity_pa: f64,
}

/// Why an element update could not proceed.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum ElementFailure {
    /// Zero or negative volume: the element has turned inside out.
    Inverted {
        /// The volume the update found (m^3).
        volume_m3: f64,
    },
    /// A non-finite stress or force came out of the update.
    NonFinite,
}

/// Constant inputs of one element update.
#[derive(Clone, Copy, Debug)]
pub struct ElementConstants<'a> {
    /// Volume at the start of the run (m^3).
    pub initial_volume_m3: f64,
    /// Element mass `rho0 V0` (kg).
    pub mass_kg: f64,
    /// The element's material model.
    pub material: &'a dyn SolidMaterial,
    /// Hourglass control and bulk viscosity of the body.
    pub params: ElementParams,
    /// Factor on the element's mass in its stable time step (the body's mass scaling).
    pub mass_scaling: f64,
}

/// One explicit update of a hexahedron: geometry at the current positions `x`, rate of
/// deformation from the mid-step velocities `v` over the interval `dt` that led to `x`,
/// objective (Jaumann) stress update through the material, bulk viscosity, internal and
/// hourglass nodal forces (written to `forces`, one per corner) and the element's stable
/// time step.
pub fn update(
    x: &[DVec3; 8],
    v: &[DVec3; 8],
    dt: f64,
    constants: &ElementConstants,
    history: &mut ElementHistory,
    forces: &mut [DVec3; 8],
) -> Result<ElementOutput, ElementFailure> {
    let geom = geometry(x);
    let volume = geom.volume;
    if !(volume > 0.0) {
        return Err(ElementFailure::Inverted { volume_m3: volume });
    }
    let l = velocity_gradient(&geom, v);
    let d = SymTensor::sym_of(&l);
    let w = Spin::of(&l);
    let relative_volume = volume / constants.initial_volume_m3;
    let density = constants.mass_kg / volume;
    let mut input = MaterialInput {
        rate_of_deformation: d,
        dt,
        relative_volume,
        relative_volume_old: history.volume_old_m3 / constants.initial_volume_m3,
        density,
        bulk_viscosity_pa: 0.0,
        initial_volume_m3: constants.initial_volume_m3,
    };

    // Objective stress update: rotate the old stress with the spin (Jaumann rate), then let
    // the material integrate the rate of deformation.
    let old = history.stress.rotate_objective(&w, dt);
    history.strain = history.strain.rotate_objective(&w, dt).add(&d.scale(dt));

    // Bulk viscosity pressure (positive in compression), active only while the element is
    // compressing, where shocks form: q = rho L (b2^2 L eps_v^2 - b1 c eps_v) for eps_v < 0
    // (von Neumann-Richtmyer quadratic plus Landshoff linear term, as in LS-DYNA), with the
    // wave speed at the start of the increment.
    let c_old = constants.material.moduli(&old, &input).wave_speed(density);
    let length = characteristic_length(x, volume);
    let vol_rate = d.trace();
    let bv = constants.params.bulk_viscosity;
    let q = if vol_rate < 0.0 {
        density
            * length
            * (bv.quadratic * bv.quadratic * length * vol_rate * vol_rate
                - bv.linear * c_old * vol_rate)
    } else {
        0.0
    };
    input.bulk_viscosity_pa = q;

    // The material advances stress, internal energy (per unit initial volume) and its state.
    let mut stress = old;
    let mut energy = history.internal_energy_j / constants.initial_volume_m3;
    constants
        .material
        .update(&mut stress, &mut energy, &mut history.material, &input);
    history.internal_energy_j = energy * constants.initial_volume_m3;
    history.stress = stress;
    history.volume_old_m3 = volume;

    let moduli = constants.material.moduli(&stress, &input);
    let c = moduli.wave_speed(density);
    let (gradient_bound, gradient_trace) = gradient_norms(&geom);
    let scaled_density = density * constants.mass_scaling;
    let omega = frequency_of(gradient_bound, &moduli, scaled_density);
    let stable_time_step_s = damped_step(omega, length, &moduli, scaled_density, &bv, vol_rate);

    // Internal forces f_I = -V sigma_eff B_I, sigma_eff = sigma - q I.
    let sigma_eff = stress.add_isotropic(-q);
    for (f, b) in forces.iter_mut().zip(geom.b.iter()) {
        *f = -volume * sigma_eff.mul_vec(*b);
    }

    // Hourglass: shape vectors (FB81 eq. 42) and modal velocities
    // qdot_alpha = sum_I v_I gamma_alpha,I (FB81 eq. 44), in one sweep.
    let mut gamma = [[0.0; 8]; 4];
    let mut qdot = [DVec3::ZERO; 4];
    let mut mode_energy = 0.0;
    let node_mass = 0.125 * constants.mass_kg;
    for alpha in 0..4 {
        let mut s = DVec3::ZERO;
        let mut norm2 = 0.0;
        let hc = geom.hourglass_coord[alpha];
        for i in 0..8 {
            let g = PHI[3 + alpha][i] - hc.dot(geom.b[i]);
            gamma[alpha][i] = g;
            s += g * v[i];
            norm2 += g * g;
        }
        qdot[alpha] = s;
        // Kinetic energy of the velocity projected on the normalised mode shape.
        mode_energy += 0.5 * node_mass * s.length_squared() / norm2;
    }
    let hg = constants.params.hourglass;
    let mut hg_force = [DVec3::ZERO; 4];
    match hg.form {
        HourglassForm::Off => {}
        HourglassForm::Viscous => {
            // Q_alpha = (kappa/4) rho c V^(2/3) qdot_alpha: the viscous form of FB81 sec. 5
            // as normalised in common explicit codes (LS-DYNA hourglass types 1-3).
            let cv = 0.25 * hg.coefficient * density * c * volume.powf(2.0 / 3.0);
            for alpha in 0..4 {
                hg_force[alpha] = cv * qdot[alpha];
                history.hourglass_energy_j += cv * qdot[alpha].length_squared() * dt;
            }
        }
        HourglassForm::Stiffness => {
            // Q_alpha += k qdot_alpha dt with k = kappa (rho c^2) V (B_iI B_iI) / 8. For a cube
            // of side h this puts the hourglass frequency at sqrt(3 kappa) of the highest
            // physical mode 2c/h: stable under the usual step, stiff enough to stop drift.
            let k = hg.coefficient * density * c * c * volume * gradient_trace * 0.125;
            for alpha in 0..4 {
                let old_q = history.hourglass_force[alpha];
                let rotated = old_q + dt * w.mul_vec(old_q);
                let new_q = rotated + k * dt * qdot[alpha];
                history.hourglass_energy_j += 0.5 * (rotated + new_q).dot(qdot[alpha]) * dt;
                history.hourglass_force[alpha] = new_q;
                hg_force[alpha] = new_q;
            }
        }
    }
    if hg.form != HourglassForm::Off {
        for (i, f) in forces.iter_mut().enumerate() {
            for alpha in 0..4 {
                *f -= gamma[alpha][i] * hg_force[alpha];
            }
        }
    }

    if !stress.xx.is_finite()
        || !stress.yy.is_finite()
        || !stress.zz.is_finite()
        || forces.iter().any(|f| !f.is_finite())
    {
        return Err(ElementFailure::NonFinite);
    }
    Ok(ElementOutput {
        volume_m3: volume,
        stable_time_step_s,
        hourglass_mode_energy_j: mode_energy,
        bulk_viscosity_pa: q,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn unit_cube(side: f64) -> [DVec3; 8] {
        let mut x = [DVec3::ZERO; 8];
        for (i, p) in x.iter_mut().enumerate() {
            let s = NODE_XI[i];
            *p = DVec3::new(s[0] + 1.0, s[1] + 1.0, s[2] + 1.0) * (0.5 * side);
        }
        x
    }

    /// A distorted but valid hexahedron.
    fn distorted() -> [DVec3; 8] {
        let mut x = unit_cube(1.0);
        let jitter = [
            [0.05, -0.02, 0.03],
            [0.1, 0.04, -0.05],
            [-0.07, 0.12, 0.02],
            [0.03, -0.06, 0.08],
            [-0.04, 0.02, 0.15],
            [0.06, -0.09, -0.03],
            [0.2, 0.1, 0.05],
            [-0.05, 0.07, -0.1],
        ];
        for (p, j) in x.iter_mut().zip(jitter) {
            *p += DVec3::from(j);
        }
        x
    }

    /// Reference: 2x2x2 Gauss quadrature of det J and of dN/dx det J.
    fn gauss_reference(x: &[DVec3; 8]) -> (f64, [DVec3; 8]) {
        let g = 1.0 / 3f64.sqrt();
        let mut vol = 0.0;
        let mut bv = [DVec3::ZERO; 8];
        for &p in &[-g, g] {
            for &q in &[-g, g] {
                for &r in &[-g, g] {
                    // dN_I/dxi at (p,q,r)
                    let mut dn = [[0.0; 3]; 8];
                    for (i, s) in NODE_XI.iter().enumerate() {
                        dn[i][0] = 0.125 * s[0] * (1.0 + s[1] * q) * (1.0 + s[2] * r);
                        dn[i][1] = 0.125 * s[1] * (1.0 + s[0] * p) * (1.0 + s[2] * r);
                        dn[i][2] = 0.125 * s[2] * (1.0 + s[0] * p) * (1.0 + s[1] * q);
                    }
                    let mut j = DMat3::ZERO; // columns: dx/dxi, dx/deta, dx/dzeta
                    for i in 0..8 {
                        j.x_axis += x[i] * dn[i][0];
                        j.y_axis += x[i] * dn[i][1];
                        j.z_axis += x[i] * dn[i][2];
                    }
                    let det = j.determinant();
                    vol += det;
                    let jinv_t = j.inverse().transpose();
                    for i in 0..8 {
                        let dxi = DVec3::from(dn[i]);
                        bv[i] += jinv_t * dxi * det;
                    }
                }
            }
        }
        for b in bv.iter_mut() {
            *b /= vol;
        }
        (vol, bv)
    }

    #[test]
    fn cube_volume_and_gradient() {
        let x = unit_cube(2.0);
        let g = geometry(&x);
        assert!((g.volume - 8.0).abs() < 1e-12);
        for (i, b) in g.b.iter().enumerate() {
            let s = DVec3::from(NODE_XI[i]);
            // dN_I/dx at the centre of a cube of side h is xi_I / (4 h).
            assert!((*b - s / 8.0).length() < 1e-14, "{i}: {b:?}");
        }
    }

    #[test]
    fn distorted_volume_and_gradient_match_gauss_quadrature() {
        let x = distorted();
        let g = geometry(&x);
        let (vol, b_ref) = gauss_reference(&x);
        assert!(
            (g.volume - vol).abs() < 1e-13 * vol,
            "{} vs {}",
            g.volume,
            vol
        );
        for (i, (b, r)) in g.b.iter().zip(b_ref).enumerate() {
            assert!((*b - r).length() < 1e-12, "{i}");
        }
        assert!((volume(&x) - vol).abs() < 1e-13);
    }

    #[test]
    fn gradient_is_volume_derivative() {
        let x = distorted();
        let g = geometry(&x);
        let h = 1e-6;
        for i in 0..8 {
            for axis in 0..3 {
                let mut xp = x;
                let mut xm = x;
                xp[i][axis] += h;
                xm[i][axis] -= h;
                let dvdx = (volume(&xp) - volume(&xm)) / (2.0 * h);
                assert!((dvdx / g.volume - g.b[i][axis]).abs() < 1e-8);
            }
        }
    }

    #[test]
    fn gradient_is_consistent_for_linear_fields() {
        // sum_I B_I = 0 and sum_I x_I (x) B_I = identity: linear fields are differentiated exactly.
        let x = distorted();
        let g = geometry(&x);
        let sum: DVec3 = g.b.iter().copied().sum();
        assert!(sum.length() < 1e-13);
        let l = velocity_gradient(&g, &x);
        assert!(
            (l - DMat3::IDENTITY)
                .abs()
                .to_cols_array()
                .iter()
                .all(|e| *e < 1e-12)
        );
    }

    #[test]
    fn hourglass_shapes_are_orthogonal_to_linear_fields() {
        let x = distorted();
        let g = geometry(&x);
        let gamma = hourglass_shape(&g);
        for row in gamma.iter() {
            let s: f64 = row.iter().sum();
            assert!(s.abs() < 1e-12);
            let mut m = DVec3::ZERO;
            for i in 0..8 {
                m += row[i] * x[i];
            }
            assert!(m.length() < 1e-12, "{m:?}");
        }
    }

    #[test]
    fn corner_jacobians_of_a_cube_are_equal() {
        let x = unit_cube(1.0);
        assert!((jacobian_ratio(&x) - 1.0).abs() < 1e-14);
        let mut bad = x;
        bad[6] = DVec3::new(0.1, 0.1, 0.1); // pushed through the element
        assert!(jacobian_ratio(&bad) < 0.0);
        assert!((characteristic_length(&x, 1.0) - 1.0).abs() < 1e-14);
    }

    /// The bound must cover the exact highest frequency of a free cube, whose volumetric mode
    /// (all corners moving out along the diagonals) has omega^2 = 12 K / (rho h^2), and match
    /// it (the cube's G is isotropic, so Gershgorin is exact).
    #[test]
    fn frequency_bound_is_the_free_cube_volumetric_mode() {
        let h = 2.0;
        let g = geometry(&unit_cube(h));
        let m = Moduli {
            bulk_pa: 5.0,
            shear_pa: 1.5,
        };
        let rho = 3.0;
        let omega = max_frequency(&g, &m, rho);
        assert!((omega * omega - 12.0 * m.bulk_pa / (rho * h * h)).abs() < 1e-12);
        // Without viscosity the step is 2/omega.
        let bv = BulkViscosity {
            linear: 0.0,
            quadratic: 0.0,
        };
        let dt = stable_time_step(&g, h, &m, rho, &bv, 0.0);
        assert!((dt - 2.0 / omega).abs() < 1e-12);
    }
}
