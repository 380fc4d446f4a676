//! A shape's vital statistics, as `kinshape info` reports them.

use serde::Serialize;

use crate::geometry::{contact_offset, convexity, curvature, psi, support_distance};
use crate::numeric::quadrature::{composite, panel_edges, GaussLegendre};
use crate::plate::{properties, Plate, PlateQuadrature};
use crate::shape::{AnyShape, Shape};

/// Angles sampled for extremes and convexity.
pub const INSPECT_SAMPLES: usize = 8192;

/// The geometry at one angle.
#[derive(Debug, Clone, Serialize)]
pub struct Sample {
    /// rad
    pub theta: f64,
    /// m
    pub r: f64,
    /// dR/dθ, m/rad
    pub dr: f64,
    /// d²R/dθ², m/rad²
    pub ddr: f64,
    /// polar tangential angle, rad
    pub psi: f64,
    /// axle height above the contact line, m
    pub support_distance: f64,
    /// horizontal contact offset R cos ψ, m
    pub contact_offset: f64,
    /// 1 + ψ' (> 0 where convex)
    pub convexity: f64,
    /// signed curvature, 1/m
    pub curvature: f64,
}

/// Everything `info` prints.
#[derive(Debug, Clone, Serialize)]
pub struct ShapeInfo {
    /// Start of the defined range, rad.
    pub from_rad: f64,
    /// End of the defined range, rad.
    pub to_rad: f64,
    /// Whether the shape closes on itself (a full turn).
    pub closed: bool,
    /// Plate density, kg/m³ (None: given mass properties).
    pub density_kg_m3: Option<f64>,
    /// Plate thickness, m (None: given mass properties).
    pub thickness_m: Option<f64>,
    /// Whether no plate was given and the paper's pine was assumed.
    pub plate_assumed: bool,
    /// Plate mass, kg.
    pub mass_kg: f64,
    /// J_O, the moment of inertia about the axle, kg·m².
    pub inertia_axle_kg_m2: f64,
    /// Centroid (x, y) from the axle, m.
    pub centroid_m: [f64; 2],
    /// Area of the profile, m².
    pub area_m2: f64,
    /// Perimeter of the profile, m.
    pub perimeter_m: f64,
    /// Smallest radius, m.
    pub r_min_m: f64,
    /// Where the smallest radius is, rad.
    pub theta_r_min_rad: f64,
    /// Largest radius, m.
    pub r_max_m: f64,
    /// Where the largest radius is, rad.
    pub theta_r_max_rad: f64,
    /// Whether 1 + ψ' > 0 over the whole range.
    pub convex: bool,
    /// [from, to] angle ranges where 1 + ψ' ≤ 0, rad
    pub nonconvex_ranges_rad: Vec<[f64; 2]>,
    /// smallest radius of curvature over the convex part, m
    pub min_radius_of_curvature_m: f64,
    /// Where the smallest radius of curvature is, rad.
    pub theta_min_radius_of_curvature_rad: f64,
    /// The geometry at the asked angles.
    pub samples: Vec<Sample>,
}

/// The geometry at θ.
pub fn sample(shape: &AnyShape, theta: f64) -> Sample {
    let r = Shape::<f64>::radius(shape, theta);
    Sample {
        theta,
        r: r.r,
        dr: r.dr,
        ddr: r.ddr,
        psi: psi(&r),
        support_distance: support_distance(&r),
        contact_offset: contact_offset(&r),
        convexity: convexity(&r),
        curvature: curvature(&r),
    }
}

/// Inspect `shape` cut from `plate` (`assumed` if the user gave none).
pub fn inspect(shape: &AnyShape, plate: &Plate, assumed: bool, at: &[f64]) -> ShapeInfo {
    let domain = Shape::<f64>::domain(shape);
    let props = properties::<f64>(shape, plate, &PlateQuadrature::default());
    let grid: Vec<Sample> = domain
        .grid(INSPECT_SAMPLES)
        .map(|t| sample(shape, t))
        .collect();
    let (min, max) = extremes(&grid);
    let (density, thickness) = match *plate {
        Plate::Uniform { density, thickness } => (Some(density), Some(thickness)),
        Plate::Given { .. } => (None, None),
    };
    let nonconvex = nonconvex_ranges(&grid);
    let sharpest = grid
        .iter()
        .filter(|s| s.curvature > 0.0)
        .max_by(|a, b| a.curvature.total_cmp(&b.curvature));
    ShapeInfo {
        from_rad: domain.from,
        to_rad: domain.to,
        closed: domain.closed,
        density_kg_m3: density,
        thickness_m: thickness,
        plate_assumed: assumed,
        mass_kg: props.mass,
        inertia_axle_kg_m2: props.inertia_axle,
        centroid_m: props.centroid,
        area_m2: crate::plate::area(shape),
        perimeter_m: perimeter(shape),
        r_min_m: min.r,
        theta_r_min_rad: min.theta,
        r_max_m: max.r,
        theta_r_max_rad: max.theta,
        convex: nonconvex.is_empty(),
        nonconvex_ranges_rad: nonconvex,
        min_radius_of_curvature_m: sharpest.map_or(f64::MAX, |s| 1.0 / s.curvature),
        theta_min_radius_of_curvature_rad: sharpest.map_or(domain.from, |s| s.theta),
        samples: at.iter().map(|t| sample(shape, *t)).collect(),
    }
}

fn extremes(grid: &[Sample]) -> (&Sample, &Sample) {
    let min = grid
        .iter()
        .min_by(|a, b| a.r.total_cmp(&b.r))
        .expect("grid is never empty");
    let max = grid
        .iter()
        .max_by(|a, b| a.r.total_cmp(&b.r))
        .expect("grid is never empty");
    (min, max)
}

fn nonconvex_ranges(grid: &[Sample]) -> Vec<[f64; 2]> {
    let mut ranges = Vec::new();
    let mut start: Option<f64> = None;
    for s in grid {
        match (s.convexity <= 0.0, start) {
            (true, None) => start = Some(s.theta),
            (false, Some(a)) => {
                ranges.push([a, s.theta]);
                start = None;
            }
            _ => {}
        }
    }
    if let (Some(a), Some(last)) = (start, grid.last()) {
        ranges.push([a, last.theta]);
    }
    ranges
}

/// Outline length: the curve plus, for a shape that does not close, the
/// radial edges at both ends.
pub fn perimeter(shape: &AnyShape) -> f64 {
    let domain = Shape::<f64>::domain(shape);
    let edges = panel_edges(
        domain.from,
        domain.to,
        512,
        &Shape::<f64>::breakpoints(shape),
    );
    let curve = composite(&GaussLegendre::new(8), &edges, |t: f64| {
        crate::geometry::arc_rate(&Shape::<f64>::radius(shape, t))
    });
    if domain.closed {
        curve
    } else {
        curve
            + Shape::<f64>::radius(shape, domain.from).r
            + Shape::<f64>::radius(shape, domain.to).r
    }
}
