//! # kinshape — design kinetic shapes
//!
//! A kinetic shape is a plate profile R(θ) about an axle that, pressed onto
//! flat ground through the axle, reacts with a chosen horizontal force or
//! rolls with a chosen motion (Sharpe et al., "Two-Dimensional Kinetic Shape
//! Dynamics: Verification and Application"). Data flows one way:
//!
//! problem file → typed problem → [`shape`] + plate → geometry and dynamics → report / export.
//!
//! ```
//! use kinshape::shape::{AnyShape, KsShape, Profile, Shape};
//! // The paper's back board wheel, eqs 31–33: Fv = 800 N, Fr = 200θ/(2π) + 100 N.
//! let fr = Profile::Formula(kinshape::expr::Expr::parse("200*theta/(2*pi)+100", &["theta"]).unwrap());
//! let ks = KsShape::new(fr, Profile::Constant(800.0), 0.077, 0.0, std::f64::consts::TAU).unwrap();
//! let theta = 2.0_f64;
//! let eq33 = 0.077 * ((theta * theta / 2.0 + std::f64::consts::PI * theta) / (8.0 * std::f64::consts::PI)).exp();
//! assert!((ks.radius(theta).r - eq33).abs() < 1e-12);
//! ```

#![warn(missing_docs)]

pub mod batch;
pub mod cancel;
#[cfg(feature = "cli")]
pub mod cli;
pub mod design;
pub mod error;
pub mod examples;
pub mod export;
pub mod expr;
pub mod fit;
pub mod friction;
pub mod gait;
pub mod geometry;
pub mod inspect;
pub mod integrate;
pub mod io;
pub mod load;
pub mod model;
pub mod numeric;
pub mod optim;
pub mod output;
pub mod plate;
pub mod problem;
pub mod recording;
pub mod report;
pub mod reproduce;
pub mod ride;
pub mod scalar;
#[cfg(feature = "serve")]
pub mod serve;
pub mod shape;
pub mod signal;
pub mod simulate;
pub mod spec;
pub mod trajectory;
pub mod uncertainty;

pub use error::{Error, Result};
pub use scalar::Scalar;
