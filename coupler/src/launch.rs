//! Starting the partners of a coupled case: on threads of this process (crossbeam
//! channels) or as child processes over iceoryx2 shared memory. Either way the master
//! talks to them through the same [`Partner`]s.
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};
use std::sync::{Arc, Mutex};
use std::thread::JoinHandle;
use std::time::Duration;

use hvi_case::LoadedCase;
use hvi_case::coupling::MockPartner;
use hvi_protocol::serve::serve;
use hvi_protocol::shm::{ShmChannel, ShmRun};
use hvi_protocol::{Participant, Role};

use crate::mock::{MockLoads, MockWall};
use crate::partner::{CouplerError, Partner};

/// How the partners run.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Transport {
    /// Threads of this process, with crossbeam channels.
    Threads,
    /// Child processes, with iceoryx2 shared memory.
    Shm,
}

/// What the partners need to load the same case as the master.
#[derive(Clone, Debug)]
pub struct LaunchSpec {
    /// The case file, as given to the master.
    pub case: PathBuf,
    /// Resolution preset (`--resolution`), if any.
    pub resolution: Option<String>,
    /// `--set KEY=VALUE` overrides, in order.
    pub set: Vec<String>,
    /// Accept settings outside the known-stable range (`--unsafe`, see
    /// [`hvi_case::LoadOptions::allow_unsafe`]).
    pub allow_unsafe: bool,
    /// Threads of each solver.
    pub threads: usize,
    /// The run's output folder; the partners write into `sph/` and `fem/` below it.
    pub out: PathBuf,
    /// Longest wait for any one answer.
    pub deadline: Duration,
}

/// Which program plays each side.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Player {
    /// The SPH solver (in this process, or the `sph-solver participant` process).
    Sph,
    /// The FE solver (in this process, or the `fem-solver participant` process).
    Fem,
    /// A rigid wall standing in for the structure (`[mock]` of type `rigid_wall`).
    MockWall,
    /// A pressure history standing in for the particles (`[mock]` of type `load_history`).
    MockLoads,
}

impl Player {
    /// Name of the participant (`sph-solver`, `fem-solver`, `mock-wall`, `mock-loads`): the
    /// binary that plays a solver and the name the master expects at the other end.
    pub fn name(self) -> &'static str {
        match self {
            Player::Sph => "sph-solver",
            Player::Fem => "fem-solver",
            Player::MockWall => "mock-wall",
            Player::MockLoads => "mock-loads",
        }
    }

    fn role(self) -> Role {
        match self {
            Player::Sph | Player::MockLoads => Role::Particles,
            Player::Fem | Player::MockWall => Role::Structure,
        }
    }

    /// Its output folder's name below the run's.
    pub fn folder(self) -> &'static str {
        match self {
            Player::Sph => "sph",
            Player::Fem => "fem",
            Player::MockWall | Player::MockLoads => "mock",
        }
    }

    fn out_dir(self, out: &Path) -> PathBuf {
        out.join(self.folder())
    }
}

/// The players of a coupled case: (particles, structure).
pub fn players(loaded: &LoadedCase) -> Result<(Player, Player), CouplerError> {
    let c = &loaded.case;
    let particles = match (&c.mock, c.parts.is_empty()) {
        (_, false) => Player::Sph,
        (Some(MockPartner::LoadHistory(_)), true) => Player::MockLoads,
        _ => {
            return Err(CouplerError::Setup(format!(
                "{}: a coupled case needs SPH `[[parts]]` or a `[mock]` of type load_history",
                loaded.path.display()
            )));
        }
    };
    let structure = match (&c.mock, &c.fem) {
        (Some(MockPartner::RigidWall(_)), _) => Player::MockWall,
        (_, Some(_)) => Player::Fem,
        _ => {
            return Err(CouplerError::Setup(format!(
                "{}: a coupled case needs a `[fem]` model or a `[mock]` of type rigid_wall",
                loaded.path.display()
            )));
        }
    };
    if particles == Player::MockLoads && structure == Player::MockWall {
        return Err(CouplerError::Setup(format!(
            "{}: a mock cannot play against a mock",
            loaded.path.display()
        )));
    }
    Ok((particles, structure))
}

/// Builds the participant `player` of `loaded` in this process.
pub fn build(
    player: Player,
    loaded: &LoadedCase,
    threads: usize,
    out: Option<PathBuf>,
) -> Result<Box<dyn Participant + Send>, CouplerError> {
    let setup = |e: String| CouplerError::Setup(e);
    Ok(match player {
        Player::Sph => Box::new(
            hvi_sph_solver::participant::SphParticipant::new(loaded, threads, out)
                .map_err(|e| setup(e.to_string()))?,
        ),
        Player::Fem => Box::new(
            hvi_fem_solver::participant::FemParticipant::new(loaded, threads, out)
                .map_err(|e| setup(e.to_string()))?,
        ),
        Player::MockWall => match &loaded.case.mock {
            Some(MockPartner::RigidWall(m)) => {
                let identity = crate::mock::identity(loaded, Player::MockWall.name());
                Box::new(
                    MockWall::new(m, loaded.case.interfaces.len(), identity)
                        .map_err(|e| setup(e.0))?,
                )
            }
            _ => return Err(setup("the case has no rigid_wall mock".into())),
        },
        Player::MockLoads => match &loaded.case.mock {
            Some(MockPartner::LoadHistory(m)) => {
                Box::new(MockLoads::new(loaded, m).map_err(|e| setup(e.0))?)
            }
            _ => return Err(setup("the case has no load_history mock".into())),
        },
    })
}

/// Child processes and the shared-memory namespace of a run; dropping it kills and
/// reaps the children that still run, then removes the run's iceoryx2 resources.
#[derive(Default)]
struct Processes {
    children: Vec<Arc<Mutex<Child>>>,
    shm: Option<ShmRun>,
}

impl Drop for Processes {
    fn drop(&mut self) {
        for c in self.children.drain(..) {
            if let Ok(mut c) = c.lock() {
                let _ = c.kill();
                let _ = c.wait();
            }
        }
        self.shm.take();
    }
}

/// Running partners. Dropping this stops whatever still runs. Partner threads end on
/// their own once the channels drop; one stuck in a long computation is left to the
/// process exit rather than waited for.
pub struct Launched {
    /// The particles' side (SPH or the load-history mock).
    pub particles: Partner,
    /// The structure's side (FE or the rigid-wall mock).
    pub structure: Partner,
    threads: Vec<JoinHandle<()>>,
    processes: Processes,
}

impl std::fmt::Debug for Launched {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Launched")
            .field("particles", &self.particles)
            .field("structure", &self.structure)
            .finish_non_exhaustive()
    }
}

impl Launched {
    /// After a complete run: waits for the partners to end by themselves.
    pub fn finish(mut self) {
        for t in self.threads.drain(..) {
            let _ = t.join();
        }
        for c in self.processes.children.drain(..) {
            if let Ok(mut c) = c.lock() {
                let _ = c.wait();
            }
        }
    }
}

/// Starts both partners of `loaded` on `transport`.
pub fn launch(
    loaded: &LoadedCase,
    spec: &LaunchSpec,
    transport: Transport,
) -> Result<Launched, CouplerError> {
    let (p, s) = players(loaded)?;
    match transport {
        Transport::Threads => {
            let mut threads = Vec::new();
            let mut partner = |player: Player| -> Result<Partner, CouplerError> {
                let mut participant = build(
                    player,
                    loaded,
                    spec.threads,
                    Some(player.out_dir(&spec.out)),
                )?;
                let (master_end, mut participant_end) = hvi_protocol::threads::pair(player.name());
                let deadline = spec.deadline;
                threads.push(
                    std::thread::Builder::new()
                        .name(player.name().to_owned())
                        .spawn(move || {
                            let _ = serve(participant.as_mut(), &mut participant_end, deadline);
                        })
                        .map_err(|e| CouplerError::Setup(format!("cannot start a thread: {e}")))?,
                );
                Ok(Partner::new(
                    player.name(),
                    player.role(),
                    player.folder(),
                    Box::new(master_end),
                    spec.deadline,
                ))
            };
            let particles = partner(p)?;
            let structure = partner(s)?;
            Ok(Launched {
                particles,
                structure,
                threads,
                processes: Processes::default(),
            })
        }
        Transport::Shm => {
            let run = ShmRun::new().map_err(|e| CouplerError::Setup(e.to_string()))?;
            let mut processes = Processes::default();
            let mut partners = Vec::new();
            for player in [p, s] {
                let child = Arc::new(Mutex::new(spawn(player, spec, run.prefix())?));
                processes.children.push(child.clone());
                let name = player.name();
                let liveness = Box::new(move || -> Option<String> {
                    let mut c = child.lock().ok()?;
                    match c.try_wait() {
                        Ok(Some(status)) => Some(describe_exit(status)),
                        Ok(None) => None,
                        Err(e) => Some(format!("cannot be waited for: {e}")),
                    }
                });
                let channel =
                    ShmChannel::master(&run, name, liveness, spec.deadline).map_err(|e| {
                        CouplerError::Partner {
                            partner: name.to_owned(),
                            step: 0,
                            message: format!("did not connect: {e}"),
                        }
                    })?;
                partners.push(Partner::new(
                    name,
                    player.role(),
                    player.folder(),
                    Box::new(channel),
                    spec.deadline,
                ));
            }
            processes.shm = Some(run);
            let structure = partners.pop();
            let particles = partners.pop();
            match (particles, structure) {
                (Some(particles), Some(structure)) => Ok(Launched {
                    particles,
                    structure,
                    threads: Vec::new(),
                    processes,
                }),
                _ => Err(CouplerError::Setup("partners missing".into())),
            }
        }
    }
}

/// "killed by signal 9 (SIGKILL)" or "exited with status 3".
fn describe_exit(status: std::process::ExitStatus) -> String {
    use std::os::unix::process::ExitStatusExt;
    match (status.code(), status.signal()) {
        (_, Some(9)) => "killed by signal 9 (SIGKILL)".to_owned(),
        (_, Some(s)) => format!("killed by signal {s}"),
        (Some(c), _) => format!("exited with status {c}"),
        _ => format!("ended ({status})"),
    }
}

/// The program of `player`: the solvers' binaries next to this one, the mocks this
/// binary itself.
fn program(player: Player) -> Result<PathBuf, CouplerError> {
    let exe = std::env::current_exe()
        .map_err(|e| CouplerError::Setup(format!("cannot locate the coupler binary: {e}")))?;
    if matches!(player, Player::MockWall | Player::MockLoads) {
        return Ok(exe);
    }
    // Next to this binary, or one folder up for test and bench binaries (target/*/deps).
    let beside = exe.with_file_name(player.name());
    let above = exe
        .parent()
        .and_then(|d| d.parent())
        .map(|d| d.join(player.name()));
    if let Some(path) = [Some(beside.clone()), above]
        .into_iter()
        .flatten()
        .find(|p| p.is_file())
    {
        Ok(path)
    } else {
        let path = beside;
        Err(CouplerError::Setup(format!(
            "{} not found next to {} (build the workspace: cargo build --release)",
            path.display(),
            exe.display()
        )))
    }
}

fn spawn(player: Player, spec: &LaunchSpec, prefix: &str) -> Result<Child, CouplerError> {
    use std::os::unix::process::CommandExt;
    let mut cmd = Command::new(program(player)?);
    match player {
        Player::Sph | Player::Fem => {
            cmd.arg("participant");
        }
        Player::MockWall | Player::MockLoads => {
            cmd.arg("mock");
        }
    }
    cmd.arg(&spec.case)
        .arg("--connect")
        .arg(prefix)
        .arg("--out")
        .arg(player.out_dir(&spec.out))
        .arg("--threads")
        .arg(spec.threads.to_string())
        .arg("--deadline-s")
        .arg(spec.deadline.as_secs_f64().to_string());
    if let Some(r) = &spec.resolution {
        cmd.arg("--resolution").arg(r);
    }
    for s in &spec.set {
        cmd.arg("--set").arg(s);
    }
    if spec.allow_unsafe {
        cmd.arg("--unsafe");
    }
    // Own process group: a Ctrl-C at the terminal reaches only the coupler, which then
    // stops its partners itself.
    cmd.process_group(0).stdin(Stdio::null());
    cmd.spawn()
        .map_err(|e| CouplerError::Setup(format!("cannot start {}: {e}", player.name())))
}
