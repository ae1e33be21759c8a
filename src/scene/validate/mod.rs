//! Physical and structural checks of a parsed scene. Every rule names the field it is
//! about, so the error can point at its line in the file.

use std::collections::HashSet;

use crate::scene::locate::FieldPath;
use crate::scene::schema::*;

pub use crate::scene::locate::Issue;

mod bodies;
mod fluids;
mod materials;
mod meshes;
mod run;

use bodies::*;
use fluids::*;
use materials::*;
use meshes::*;
use run::*;

/// Largest mesh kerf accepts from one generator (elements): beyond it a typo in an element
/// size would exhaust memory before anything useful happens.
pub const MAX_ELEMENTS_PER_BODY: f64 = 5.0e7;

/// Collects issues; the checks every validator shares.
#[derive(Default)]
pub(crate) struct Checker {
    pub issues: Vec<Issue>,
}

impl Checker {
    pub fn fail(&mut self, path: FieldPath, message: impl Into<String>) {
        self.issues.push(Issue {
            path,
            message: message.into(),
        });
    }

    pub fn positive(&mut self, path: FieldPath, what: &str, v: f64) {
        if !(v > 0.0 && v.is_finite()) {
            self.fail(path, format!("{what} must be positive and finite, got {v}"));
        }
    }

    pub fn non_negative(&mut self, path: FieldPath, what: &str, v: f64) {
        if !(v >= 0.0 && v.is_finite()) {
            self.fail(path, format!("{what} must be zero or positive, got {v}"));
        }
    }

    pub fn finite3(&mut self, path: FieldPath, what: &str, v: Vec3) {
        if !(v.0.is_finite() && v.1.is_finite() && v.2.is_finite()) {
            self.fail(path, format!("{what} must be finite, got {v:?}"));
        }
    }
}

/// A body refers to a material the scene does not define.
fn unknown_material(c: &mut Checker, path: FieldPath, name: &str, scene: &Scene) {
    let known: Vec<_> = scene.materials.keys().map(|k| format!("'{k}'")).collect();
    let known = if known.is_empty() {
        "none".to_string()
    } else {
        known.join(", ")
    };
    c.fail(
        path,
        format!("unknown material '{name}' (defined: {known})"),
    );
}

/// `name` must be a solid body of the scene.
fn check_solid_body(c: &mut Checker, path: FieldPath, name: &str, scene: &Scene) {
    let solid = scene
        .bodies
        .iter()
        .any(|b| matches!(b, Body::Solid(s) if s.name == name));
    if !solid {
        c.fail(path, format!("'{name}' is not a solid body of this scene"));
    }
}

fn components(v: Vec3) -> [f64; 3] {
    [v.0, v.1, v.2]
}

/// The unit vector along `v` (`None` for a zero or non-finite one).
fn unit(v: Vec3) -> Option<[f64; 3]> {
    let a = components(v);
    let len = a.iter().map(|x| x * x).sum::<f64>().sqrt();
    (len > 0.0 && len.is_finite()).then(|| a.map(|x| x / len))
}

/// Whether the scene has a body of this name.
fn body_exists(scene: &Scene, name: &str) -> bool {
    scene.bodies.iter().any(|b| b.name() == name)
}

/// Whether the scene's body of this name is a fluid.
fn is_fluid(scene: &Scene, name: &str) -> bool {
    scene
        .bodies
        .iter()
        .any(|b| b.name() == name && matches!(b, Body::Fluid(_)))
}

/// Whether the scene's body of this name is a rigid solid.
fn is_rigid(scene: &Scene, name: &str) -> bool {
    scene
        .bodies
        .iter()
        .any(|b| matches!(b, Body::Solid(s) if s.name == name && s.rigid.is_some()))
}

/// Every check of a scene, part by part in the file's order; the issues in that order.
pub fn validate(scene: &Scene) -> Vec<Issue> {
    let mut c = Checker::default();
    check_name_and_contact(&mut c, scene);
    check_materials(&mut c, scene);
    check_bodies(&mut c, scene);
    check_boundary_conditions(&mut c, scene);
    check_loads(&mut c, scene);
    check_walls(&mut c, scene);
    check_outlets(&mut c, scene);
    c.finite3(
        FieldPath::root().field("gravity"),
        "gravity (m/s^2)",
        scene.gravity,
    );
    check_sph(&mut c, scene);
    check_time(&mut c, scene);
    check_impact(&mut c, scene);
    check_output(&mut c, scene);
    check_diagnostics(&mut c, scene);
    c.issues
}
