//! A UAV node's end of the world link: blocking calls on a runtime of its own.

use std::time::{Duration, Instant};

use anyhow::Context;
use tonic::transport::Channel;

use crate::{
    lockstep::StepResult,
    proto::{world_client::WorldClient, DescribeRequest, Description, ResetRequest, StepRequest},
};

/// UAV `agent`'s connection to a world.
pub struct WorldLink {
    rt: tokio::runtime::Runtime,
    client: WorldClient<Channel>,
    agent: u32,
    /// What the world is.
    pub description: Description,
}

fn status(e: tonic::Status) -> anyhow::Error {
    anyhow::anyhow!("world: {} ({:?})", e.message(), e.code())
}

impl WorldLink {
    /// Connects to the world at `address` (`HOST:PORT`) as UAV `agent`, trying again until
    /// `connect_timeout` has passed (the world may still be computing its fire).
    pub fn connect(address: &str, agent: usize, connect_timeout: Duration) -> anyhow::Result<Self> {
        let rt = tokio::runtime::Builder::new_current_thread().enable_all().build()?;
        let uri = format!("http://{address}");
        let endpoint = Channel::from_shared(uri.clone())
            .with_context(|| format!("world address {address:?}: not HOST:PORT"))?
            .tcp_nodelay(true);
        let deadline = Instant::now() + connect_timeout;
        let channel = loop {
            match rt.block_on(endpoint.connect()) {
                Ok(c) => break c,
                Err(e) if Instant::now() >= deadline => {
                    return Err(anyhow::anyhow!("no world at {address} after {connect_timeout:?}: {e}"))
                }
                Err(_) => std::thread::sleep(Duration::from_millis(100)),
            }
        };
        let mut client = WorldClient::new(channel);
        let description = rt.block_on(client.describe(DescribeRequest {})).map_err(status)?.into_inner();
        if agent >= description.n_agents as usize {
            anyhow::bail!("agent {agent}: the world's fleet has {} UAVs", description.n_agents);
        }
        Ok(Self { rt, client, agent: agent as u32, description })
    }

    /// Joins episode `episode`; its first observation once it starts.
    pub fn reset(&mut self, episode: usize) -> anyhow::Result<Vec<f32>> {
        let req = ResetRequest { agent: self.agent, episode: episode as u32 };
        Ok(self.rt.block_on(self.client.reset(req)).map_err(status)?.into_inner().obs)
    }

    /// Sends the action for step `step` of `episode`; what the UAV sees once the fleet has
    /// stepped.
    pub fn step(&mut self, episode: usize, step: usize, action: &[f32]) -> anyhow::Result<StepResult> {
        let req = StepRequest {
            agent: self.agent,
            episode: episode as u32,
            step: step as u32,
            action: action.to_vec(),
        };
        let r = self.rt.block_on(self.client.step(req)).map_err(status)?.into_inner();
        Ok(StepResult {
            next_obs: r.next_obs,
            reward: r.reward,
            terminated: r.terminated,
            truncated: r.truncated,
            deviation: r.deviation,
        })
    }
}
