//! The world served over gRPC (tonic), on a runtime of its own.

use std::{net::SocketAddr, sync::Arc, thread::JoinHandle, time::Duration};

use anyhow::Context;
use tonic::{Request, Response, Status};

use crate::{
    lockstep::{Lockstep, WorldError},
    proto::{
        world_server::{World, WorldServer as Service},
        DescribeRequest, Description, Observation, ResetRequest, StepReply, StepRequest,
    },
};

struct Handler(Arc<Lockstep>);

impl From<WorldError> for Status {
    fn from(e: WorldError) -> Self {
        match e {
            WorldError::Invalid(m) => Status::invalid_argument(m),
            WorldError::OutOfStep(m) => Status::failed_precondition(m),
            WorldError::Finished(m) => Status::out_of_range(m),
        }
    }
}

#[tonic::async_trait]
impl World for Handler {
    async fn describe(&self, _: Request<DescribeRequest>) -> Result<Response<Description>, Status> {
        let d = &self.0.description;
        Ok(Response::new(Description {
            scenario: d.scenario.clone(),
            method: d.method.clone(),
            seed: d.seed,
            n_agents: d.n_agents as u32,
            obs_dim: d.obs_dim as u32,
            act_dim: d.act_dim as u32,
            episodes: d.episodes as u32,
        }))
    }

    async fn reset(&self, req: Request<ResetRequest>) -> Result<Response<Observation>, Status> {
        let r = req.into_inner();
        let obs = self.0.reset(r.agent as usize, r.episode as usize).await?;
        Ok(Response::new(Observation { episode: r.episode, obs }))
    }

    async fn step(&self, req: Request<StepRequest>) -> Result<Response<StepReply>, Status> {
        let r = req.into_inner();
        let out = self.0.step(r.agent as usize, r.episode as usize, r.step as usize, &r.action).await?;
        Ok(Response::new(StepReply {
            next_obs: out.next_obs,
            reward: out.reward,
            terminated: out.terminated,
            truncated: out.truncated,
            deviation: out.deviation,
        }))
    }
}

/// A world listening on a TCP address, served from a thread of its own until it is stopped
/// or dropped.
pub struct WorldServer {
    /// The world served.
    pub world: Arc<Lockstep>,
    /// Where it listens (the port chosen, if asked for port 0).
    pub address: SocketAddr,
    stop: Option<tokio::sync::oneshot::Sender<()>>,
    thread: Option<JoinHandle<anyhow::Result<()>>>,
}

impl WorldServer {
    /// Binds `address` (port 0: any free port) and serves `world`.
    pub fn start(world: Arc<Lockstep>, address: &str) -> anyhow::Result<Self> {
        let addr: SocketAddr =
            address.parse().with_context(|| format!("world address {address:?}: not HOST:PORT"))?;
        let listener =
            std::net::TcpListener::bind(addr).with_context(|| format!("binding the world to {addr}"))?;
        listener.set_nonblocking(true)?;
        let address = listener.local_addr()?;
        let (stop, stopped) = tokio::sync::oneshot::channel::<()>();
        let served = world.clone();
        let thread = std::thread::Builder::new().name("fireswarm-world".into()).spawn(move || {
            let rt = tokio::runtime::Builder::new_multi_thread().worker_threads(2).enable_all().build()?;
            rt.block_on(async move {
                let listener = tokio::net::TcpListener::from_std(listener)?;
                let incoming = tonic::transport::server::TcpIncoming::from(listener).with_nodelay(Some(true));
                tonic::transport::Server::builder()
                    .add_service(Service::new(Handler(served)))
                    .serve_with_incoming_shutdown(incoming, async {
                        let _ = stopped.await;
                    })
                    .await?;
                Ok(())
            })
        })?;
        Ok(Self { world, address, stop: Some(stop), thread: Some(thread) })
    }

    /// Blocks until every episode has been flown, or `timeout` has passed; says which.
    pub fn wait_finished(&self, timeout: Option<Duration>) -> bool {
        let deadline = timeout.map(|t| std::time::Instant::now() + t);
        while !self.world.finished() {
            if deadline.is_some_and(|d| std::time::Instant::now() >= d) {
                return false;
            }
            std::thread::sleep(Duration::from_millis(20));
        }
        true
    }

    /// Stops serving and waits for the server's thread.
    pub fn stop(&mut self) -> anyhow::Result<()> {
        if let Some(s) = self.stop.take() {
            let _ = s.send(());
        }
        match self.thread.take() {
            Some(t) => t.join().map_err(|_| anyhow::anyhow!("the world's server thread panicked"))?,
            None => Ok(()),
        }
    }
}

impl Drop for WorldServer {
    fn drop(&mut self) {
        let _ = self.stop();
    }
}
