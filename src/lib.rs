//! neurohjr: Hamilton-Jacobi reachability obstacle avoidance, learned by a PINN and solved on a
//! grid, headless (this library, the CLI, the tests) and in the browser (the app).
//!
//! # A map of the crate
//!
//! The modules follow the paper's sections, each using only the ones above it:
//!
//! | module | what it holds |
//! |---|---|
//! | [`scenario`] | the world: size, start, goal, obstacles, the built-in and random worlds, JSON |
//! | [`dynamics`] | the vehicle x' = u with box control, distances to the unsafe discs |
//! | [`hjr`] | the grid solvers of the minimum time T (sweep, level set) and the box policy on a time field |
//! | [`sim`] | the sensor, the [`sim::Controller`] trait, the grid HJR and straight-line controllers, the rollout and how a run ends |
//! | [`pinn`] | the networks (NeuroHJR's safety value and control, NeuroHJR-T's time), their losses, sampling, training and controllers |
//! | [`report`] | the evaluation (`reproduce`): Monte Carlo, Tables I–III, safety, accuracy, verification, the unseen worlds, figures and the docs' generated pages |
//! | [`mod@bench`] | the benchmarks and the scaling study |
//! | [`worker`] | the compute worker: its message protocol and engine, a thread natively and a Web Worker in the browser |
//! | [`share`] | the state carried by a link |
//! | [`json`] | JSON input whose errors name the field |
//! | [`mod@names`] | each enum's names (CLI, tables, files, app) written once |
//! | `app` | the egui UI (feature `app`, on by default) |
//!
//! A first reading: [`Scenario`] and [`sim::rollout`] (one run of a controller through a
//! world), then [`hjr::solve`] (the grid's answer) and [`pinn::Trainer`] (a network trained on a
//! world), then [`report::reproduce`] (the paper's evaluation).

#![warn(missing_docs)]

pub mod dynamics;
pub mod hjr;
pub mod scenario;
pub mod sim;

pub use scenario::{Point, Scenario, ScenarioError};
pub mod bench;
pub mod pinn;
pub mod report;
pub mod share;
pub mod worker;

pub mod json;
pub mod names;
mod par;

#[cfg(feature = "app")]
pub mod app;
