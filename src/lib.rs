//! neurohjr: Hamilton-Jacobi reachability obstacle avoidance, learned by a PINN and solved on a
//! grid, headless (this library, the CLI, the tests) and in the browser (the app).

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

#[cfg(feature = "app")]
pub mod app;
