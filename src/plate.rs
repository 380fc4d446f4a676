//! Mass properties of a shape cut from a uniform plate (paper eqs 6, 9).
//!
//! Integrals over the polar region 0 ≤ r ≤ R(θ), θ ∈ [from, to]: for a shape
//! that does not close the region is bounded by the radial edges at `from`
//! and `to`, which the polar formulas already include.

use serde::{Deserialize, Serialize};

use crate::error::{field_error, Result};
use crate::numeric::quadrature::{composite, panel_edges, GaussLegendre};
use crate::scalar::Scalar;
use crate::shape::Shape;

/// Mass, inertia about the axle and centroid.
#[derive(Debug, Clone, Copy)]
pub struct MassProperties<D> {
    /// m, kg.
    pub mass: D,
    /// J_O about the axle, kg·m².
    pub inertia_axle: D,
    /// Centroid (x, y) in the shape's frame (θ measured from +x), m.
    pub centroid: [D; 2],
}

impl<D: Scalar> MassProperties<D> {
    /// J about the centroid, J_c = J_O − m|c|².
    pub fn inertia_centroid(&self) -> D {
        self.inertia_axle
            - self.mass
                * (self.centroid[0] * self.centroid[0] + self.centroid[1] * self.centroid[1])
    }
}

/// How the plate is described in a problem file: density and thickness, or
/// the mass properties directly (the paper's board wheels carry rollers).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PlateSpec {
    /// kg/m³
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub density: Option<f64>,
    /// m
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub thickness: Option<f64>,
    /// kg
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub mass: Option<f64>,
    /// kg·m² about the axle
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub inertia: Option<f64>,
    /// m, in the shape frame (default: at the axle)
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub centroid: Option<[f64; 2]>,
}

/// A validated plate.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Plate {
    /// Uniform plate: density kg/m³ and thickness m.
    Uniform {
        /// kg/m³
        density: f64,
        /// m
        thickness: f64,
    },
    /// Given properties.
    Given {
        /// kg
        mass: f64,
        /// J_O about the axle, kg·m².
        inertia: f64,
        /// (x, y) from the axle, m.
        centroid: [f64; 2],
    },
}

/// Densest plate accepted, kg/m³ (osmium is 22 590).
pub const MAX_DENSITY: f64 = 1e5;
/// Thickest plate accepted, m.
pub const MAX_THICKNESS: f64 = 10.0;
/// Heaviest given plate, kg, and largest given J_O, kg·m².
pub const MAX_PLATE_MASS: f64 = 1e4;
/// Largest given J_O, kg·m².
pub const MAX_PLATE_INERTIA: f64 = 1e4;

fn positive(value: f64, field: &str, unit: &str) -> Result<f64> {
    let max = match field {
        "density" => MAX_DENSITY,
        "thickness" => MAX_THICKNESS,
        "mass" => MAX_PLATE_MASS,
        _ => MAX_PLATE_INERTIA,
    };
    crate::error::positive_at_most(value, field, unit, max)
}

impl PlateSpec {
    /// Check that exactly one description is complete and physical.
    pub fn build(&self) -> Result<Plate> {
        let uniform = self.density.is_some() || self.thickness.is_some();
        let given = self.mass.is_some() || self.inertia.is_some() || self.centroid.is_some();
        match (uniform, given) {
            (true, false) => {
                let density = positive(
                    self.density.ok_or_else(|| {
                        field_error("density", "expected kg/m³ alongside thickness")
                    })?,
                    "density",
                    "kg/m³",
                )?;
                let thickness = positive(
                    self.thickness
                        .ok_or_else(|| field_error("thickness", "expected m alongside density"))?,
                    "thickness",
                    "m",
                )?;
                Ok(Plate::Uniform { density, thickness })
            }
            (false, true) => {
                let mass = positive(
                    self.mass
                        .ok_or_else(|| field_error("mass", "expected kg alongside inertia"))?,
                    "mass",
                    "kg",
                )?;
                let inertia = positive(
                    self.inertia
                        .ok_or_else(|| field_error("inertia", "expected kg·m² alongside mass"))?,
                    "inertia",
                    "kg·m²",
                )?;
                let centroid = self.centroid.unwrap_or([0.0, 0.0]);
                if !centroid.iter().all(|c| c.is_finite()) {
                    return Err(field_error("centroid", "expected finite [x, y] in m"));
                }
                let c2 = centroid[0] * centroid[0] + centroid[1] * centroid[1];
                if inertia < mass * c2 {
                    return Err(field_error(
                        "inertia",
                        format!(
                            "expected J_O ≥ m|c|² = {:.6e} kg·m² (parallel-axis theorem)",
                            mass * c2
                        ),
                    ));
                }
                Ok(Plate::Given {
                    mass,
                    inertia,
                    centroid,
                })
            }
            (true, true) => Err(field_error(
                "",
                "expected either density + thickness or mass + inertia (+ centroid), not both",
            )),
            (false, false) => Err(field_error(
                "",
                "expected density + thickness, or mass + inertia",
            )),
        }
    }
}

/// Quadrature used for plate integrals.
#[derive(Debug, Clone)]
pub struct PlateQuadrature {
    rule: GaussLegendre,
    panels: usize,
}

impl Default for PlateQuadrature {
    /// 512 panels × 8 points, split at the shape's breakpoints: converged to
    /// rounding for every shape in the paper.
    fn default() -> Self {
        PlateQuadrature {
            rule: GaussLegendre::new(8),
            panels: 512,
        }
    }
}

impl PlateQuadrature {
    /// A rule with `points` Gauss points on each of `panels` panels.
    pub fn new(panels: usize, points: usize) -> Self {
        PlateQuadrature {
            rule: GaussLegendre::new(points),
            panels,
        }
    }
}

/// m = ρt/2 ∫R² (eq 9), J_O = ρt/4 ∫R⁴ (eq 6), c = (ρt/3m) ∫R³(cos θ, sin θ).
pub fn uniform_properties<D: Scalar>(
    shape: &dyn Shape<D>,
    density: f64,
    thickness: f64,
    quad: &PlateQuadrature,
) -> MassProperties<D> {
    let domain = shape.domain();
    let edges = panel_edges(domain.from, domain.to, quad.panels, &shape.breakpoints());
    let rho_t = density * thickness;
    let moment = |power: i32, weight: fn(f64) -> f64| {
        composite(&quad.rule, &edges, |theta: D| {
            shape.radius(theta).r.powi(power) * weight(theta.re())
        })
    };
    let mass = moment(2, |_| 1.0) * (rho_t / 2.0);
    let inertia_axle = moment(4, |_| 1.0) * (rho_t / 4.0);
    let cx = moment(3, f64::cos) * (rho_t / 3.0) / mass;
    let cy = moment(3, f64::sin) * (rho_t / 3.0) / mass;
    MassProperties {
        mass,
        inertia_axle,
        centroid: [cx, cy],
    }
}

/// Mass properties of `shape` cut from `plate`.
pub fn properties<D: Scalar>(
    shape: &dyn Shape<D>,
    plate: &Plate,
    quad: &PlateQuadrature,
) -> MassProperties<D> {
    match *plate {
        Plate::Uniform { density, thickness } => {
            uniform_properties(shape, density, thickness, quad)
        }
        Plate::Given {
            mass,
            inertia,
            centroid,
        } => MassProperties {
            mass: D::from(mass),
            inertia_axle: D::from(inertia),
            centroid: [D::from(centroid[0]), D::from(centroid[1])],
        },
    }
}

/// Plate area (m²), for reports: ½∫R².
pub fn area(shape: &dyn Shape<f64>) -> f64 {
    let quad = PlateQuadrature::default();
    uniform_properties(shape, 1.0, 1.0, &quad).mass
}
