//! Tests of the simulation core: dynamics, the expert on synthetic routes, and the sensors on
//! synthetic worlds (no SUMO).

mod dynamics;
mod expert_physics;
mod sensors;
mod world;
