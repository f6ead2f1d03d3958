//! The world process of a federated run across processes (issue 11): one environment steps
//! the whole fleet in lock-step — the UAVs share one fire and see each other — and serves
//! each UAV node, over gRPC, its observation and reward; each node answers with its action.
//! On aircraft, the aircraft and their telemetry play this role.
//!
//! [`WorldServer`] serves a [`Lockstep`] world; [`WorldLink`] is a UAV node's blocking
//! client. The link's messages are `proto/world.proto`.

mod link;
mod lockstep;
mod server;

pub use link::WorldLink;
pub use lockstep::{
    Description, EpisodeRecord, Lockstep, Position, StepResult, WorldConfig, WorldError, WorldEvent,
};
pub use server::WorldServer;

/// The messages and service generated from `proto/world.proto`.
#[allow(missing_docs, clippy::all)]
pub mod proto {
    tonic::include_proto!("fireswarm.world.v1");
}
