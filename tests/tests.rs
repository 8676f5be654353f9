//! One integration-test binary (so rerun and rapier link once), made of modules.

mod analysis;
mod authors;
mod common;
mod compare;
mod fastmath;
mod fuzz;
mod gradients;
mod grid;
mod inputs;
mod integrity;
mod keys;
mod linalg;
mod live;
mod maze;
mod moore;
mod optim;
mod ppo;
mod pytorch;
mod shipped;
mod sweeps;
mod tasks;
mod vision;
