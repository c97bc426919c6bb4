//! Integration tests, one module per library module.

mod cli;
mod dynamics;
mod hjr;
mod pinn;
mod report;
mod scenario;
mod sim;
