//! Inter-process transport over iceoryx2 shared memory.
//!
//! One link between the coupler and participant `p` is four iceoryx2 services, all
//! inside the run's own namespace (the config prefix and root folder of [`ShmRun`], so
//! runs never see each other's files and a run's leftovers are easy to find):
//! - `p/to-participant` and `p/to-coupler`: publish–subscribe of a `[Record]` slice with
//!   a [`Header`] user header, one publisher and one subscriber each;
//! - `p/to-participant/wake` and `p/to-coupler/wake`: event services; the sender notifies
//!   after each sample so that the receiver sleeps instead of spinning.
//!
//! iceoryx2 defaults would lose data (a full subscriber buffer silently drops its oldest
//! sample), so the services refuse overflow, keep no history, and a full buffer makes
//! the sender retry for a bounded time. Lockstep alternation never fills the buffer of
//! two; a partner that stops reading turns into an error, never into a lost message.
//!
//! Shared memory gives no end-of-file when a partner dies, so every wait asks at least
//! every `LIVENESS_POLL` (20 ms) whether the partner still lives: the coupler through its
//! child process handle, a participant by its parent process id, and both ends through
//! the partner's iceoryx2 node (its file lock goes when its process goes).
//!
//! A killed process leaves its files behind. [`ShmRun`] removes them when the run ends:
//! the resources of dead nodes through iceoryx2's own dead-node cleanup, and the run's
//! folder and prefixed /dev/shm files only once no node of the run is left.
use std::fmt;
use std::os::unix::process::parent_id;
use std::path::PathBuf;
use std::sync::{Mutex, Once, PoisonError};
use std::time::{Duration, Instant, SystemTime, UNIX_EPOCH};

use iceoryx2::config::Config;
use iceoryx2::identifiers::UniqueNodeId;
use iceoryx2::port::listener::{Listener, ListenerWaitError};
use iceoryx2::port::notifier::Notifier;
use iceoryx2::port::publisher::Publisher;
use iceoryx2::port::subscriber::Subscriber;
use iceoryx2::port::{BackpressureAction, BackpressureInfo, SendError};
use iceoryx2::prelude::{
    AllocationStrategy, BackpressureStrategy, CallbackProgression, FileName, LogLevel, Node,
    NodeBuilder, NodeName, NodeState, Path, PortFactory, SemanticString, ServiceName,
    SignalHandlingMode, ZeroCopySend, ipc_threadsafe, set_log_level_from_env_or,
};
use iceoryx2::service::builder::event::EventOpenError;
use iceoryx2::service::builder::publish_subscribe::PublishSubscribeOpenError;
use iceoryx2::service::port_factory::{event, publish_subscribe};

use crate::serve::{ServeError, serve};
use crate::{Channel, Header, Message, MessageKind, Participant, Record, TransportError};

/// The thread-safe flavour: a [`Channel`] must be `Send` (the coupler drives
/// participants from worker threads).
type Ipc = ipc_threadsafe::Service;
type DataService = publish_subscribe::PortFactory<Ipc, [Record], WireHeader>;
type WakeService = event::PortFactory<Ipc>;

/// The user header as it travels: a [`Header`] with the `Default` iceoryx2 needs to
/// pre-fill a loaned sample (a 512-byte text array has no derived `Default`). The type
/// name is fixed so both ends agree on it wherever the wrapper lives.
#[repr(C)]
#[derive(Clone, Copy, Debug, ZeroCopySend)]
#[type_name("hvi_protocol::Header")]
struct WireHeader {
    header: Header,
}

impl Default for WireHeader {
    /// A header of no kind (code 0), overwritten before every send.
    fn default() -> Self {
        let mut header = Header::new(MessageKind::Failed, 0);
        header.kind = 0;
        Self { header }
    }
}

mod dead_runs;

pub use dead_runs::{DeadRuns, remove_dead_runs};

/// The coupler's name, as a participant reports it in errors.
const COUPLER: &str = "coupler";
/// Unread messages a subscriber holds. Lockstep needs one; the second leaves room for a
/// failure notice sent while an answer is still unread (as in the thread transport).
const BUFFER: usize = 2;
/// Records the first data segment of a publisher holds. Bigger messages make the
/// publisher reallocate to the next power of two, so any size up to the whole SPH part
/// goes through; this only keeps the common small interface cheap.
const INITIAL_SLICE_LEN: usize = 4096;
/// Longest a wait goes without asking whether the partner still lives.
const LIVENESS_POLL: Duration = Duration::from_millis(20);
/// Pause between looks while the two ends connect.
const CONNECT_POLL: Duration = Duration::from_millis(5);
/// How long a send retries while the partner's buffer is full. Lockstep never fills it,
/// so running out of patience means the partner stopped reading.
const SEND_PATIENCE: Duration = Duration::from_secs(1);
/// How long cleanup waits for another process that is cleaning the same dead node.
const CLEANUP_PATIENCE: Duration = Duration::from_secs(1);
/// Where POSIX shared memory objects show up as files.
const SHM_DIR: &str = "/dev/shm";
/// Longest run prefix. iceoryx2 names an event listener's Unix socket
/// `<root>/<prefix>/<prefix><id up to 39 digits>.event`, and a socket path has at most
/// 107 bytes; with the default root `/tmp/iceoryx2/` that leaves 23 bytes per prefix.
const MAX_PREFIX_LEN: usize = 23;

/// iceoryx2 prints its own warnings (such as "No config file was loaded") to the
/// console; the user must only see ours. `IOX2_LOG_LEVEL` still turns them on for
/// debugging the transport.
fn quiet_iceoryx2() {
    static QUIET: Once = Once::new();
    QUIET.call_once(|| set_log_level_from_env_or(LogLevel::Fatal));
}

/// The iceoryx2 config of the run named `prefix`: iceoryx2's defaults with the prefix
/// on every shared memory file and a root folder of its own. Both ends derive it from
/// the prefix alone, which is all a participant gets on its command line.
fn run_config(prefix: &str) -> Result<Config, String> {
    if prefix.is_empty()
        || prefix.len() > MAX_PREFIX_LEN
        || !prefix
            .bytes()
            .all(|b| b.is_ascii_alphanumeric() || b == b'_')
    {
        return Err(format!(
            "run prefix {prefix:?} is not 1 to {MAX_PREFIX_LEN} letters, digits or '_'"
        ));
    }
    let mut config = Config::default();
    let mut root = *config.global.root_path();
    let entry = Path::new(prefix.as_bytes()).map_err(|e| format!("run folder {prefix}: {e:?}"))?;
    root.add_path_entry(&entry)
        .map_err(|e| format!("run folder {prefix}: {e:?}"))?;
    config.global.set_root_path(&root);
    config.global.prefix =
        FileName::new(prefix.as_bytes()).map_err(|e| format!("run prefix {prefix}: {e:?}"))?;
    Ok(config)
}

/// Nanoseconds since the epoch, but never twice the same in this process, so runs
/// started in the same nanosecond (parallel tests) still get their own prefix.
fn unique_stamp() -> u128 {
    static LAST: Mutex<u128> = Mutex::new(0);
    let now = SystemTime::now()
        .duration_since(UNIX_EPOCH)
        .map_or(0, |d| d.as_nanos());
    let mut last = LAST.lock().unwrap_or_else(PoisonError::into_inner);
    *last = now.max(*last + 1);
    *last
}

/// `value` in digits and lower-case letters.
fn base36(mut value: u128) -> String {
    let mut digits = Vec::new();
    loop {
        digits.push(char::from_digit((value % 36) as u32, 36).unwrap_or('0'));
        value /= 36;
        if value == 0 {
            break;
        }
    }
    digits.iter().rev().collect()
}

/// An error of the run itself, before or after any partner is involved.
fn run_failure(reason: String) -> TransportError {
    TransportError::Failed {
        partner: "iceoryx2".to_owned(),
        reason,
    }
}

/// One coupled run's iceoryx2 namespace: a config prefix `hvi_<pid>_<nanos>_` (numbers
/// in base 36 to keep iceoryx2's socket paths short) and a root folder of the same name,
/// unique to this run. Dropping it removes every iceoryx2 resource of the run, those of
/// dead partner nodes included, so nothing stays in /dev/shm or in iceoryx2's root
/// folder. Kill and reap the participants and drop the channels first: the files of a
/// node that is still alive are left alone ([`ShmRun::close`] says so).
#[derive(Debug)]
pub struct ShmRun {
    prefix: String,
    config: Config,
    /// Cleanup already ran through [`ShmRun::close`].
    closed: bool,
}

impl ShmRun {
    /// A fresh namespace; creates no file until the first channel does.
    pub fn new() -> Result<Self, TransportError> {
        quiet_iceoryx2();
        let prefix = format!(
            "hvi_{}_{}_",
            base36(u128::from(std::process::id())),
            base36(unique_stamp())
        );
        let config = run_config(&prefix).map_err(run_failure)?;
        Ok(Self {
            prefix,
            config,
            closed: false,
        })
    }

    /// The string a participant process gets on its command line (`--connect PREFIX`).
    pub fn prefix(&self) -> &str {
        &self.prefix
    }

    /// The run's own folder under iceoryx2's root folder (static service and node
    /// descriptions live there; shared memory lives in /dev/shm under [`Self::prefix`]).
    pub fn root_folder(&self) -> PathBuf {
        PathBuf::from(self.config.global.root_path().as_str())
    }

    /// Cleans up like drop, but says what could not be removed: an error names nodes of
    /// this run that are still alive (a participant not yet killed and reaped, or a
    /// channel not yet dropped).
    pub fn close(mut self) -> Result<(), TransportError> {
        self.closed = true;
        self.clean()
    }

    /// Removes the resources of the run's dead nodes through iceoryx2, then, once no
    /// node of the run is left, the run's remaining files (the per-namespace management
    /// segment, which iceoryx2 offers no safe call to remove, and empty folders).
    fn clean(&self) -> Result<(), TransportError> {
        let root = self.root_folder();
        if root.exists() {
            let mut dead = Vec::new();
            let mut live = 0usize;
            Node::<Ipc>::list(&self.config, |state| {
                match state {
                    NodeState::Dead(view) => dead.push(view),
                    NodeState::Alive(_) | NodeState::Inaccessible(_) | NodeState::Undefined(_) => {
                        live += 1
                    }
                }
                CallbackProgression::Continue
            })
            .map_err(|e| run_failure(format!("cannot list the nodes of {}: {e:?}", self.prefix)))?;
            for view in dead {
                view.blocking_remove_stale_resources(CLEANUP_PATIENCE)
                    .map_err(|e| {
                        run_failure(format!(
                            "cannot clean a dead node of {}: {e:?}",
                            self.prefix
                        ))
                    })?;
            }
            if live > 0 {
                return Err(run_failure(format!(
                    "{live} iceoryx2 node(s) of run {} still live; their files stay",
                    self.prefix
                )));
            }
            std::fs::remove_dir_all(&root)
                .map_err(|e| run_failure(format!("cannot remove {}: {e}", root.display())))?;
        }
        let Ok(entries) = std::fs::read_dir(SHM_DIR) else {
            return Ok(());
        };
        for entry in entries.flatten() {
            if entry
                .file_name()
                .to_string_lossy()
                .starts_with(&self.prefix)
            {
                std::fs::remove_file(entry.path()).map_err(|e| {
                    run_failure(format!("cannot remove {}: {e}", entry.path().display()))
                })?;
            }
        }
        Ok(())
    }
}

impl Drop for ShmRun {
    fn drop(&mut self) {
        if !self.closed {
            // Drop cannot report; `close` is there for callers that want to know.
            let _ = self.clean();
        }
    }
}

/// How one end learns that the other is gone.
struct Liveness {
    /// The partner's iceoryx2 node, known once its ports are seen: its state turns to
    /// dead when its process dies and vanishes when it closes.
    node: Option<UniqueNodeId>,
    /// The process-level check: the coupler's look at its child, a participant's look
    /// at its parent. Some(reason) once the partner is known dead.
    process: Box<dyn FnMut() -> Option<String> + Send>,
}

impl Liveness {
    /// Some(reason) once the partner is known to be gone. A failure to list nodes
    /// proves nothing; the caller's deadline still bounds the wait.
    fn gone(&mut self, config: &Config) -> Option<String> {
        if let Some(reason) = (self.process)() {
            return Some(reason);
        }
        match Node::<Ipc>::state_of(config, self.node?) {
            Ok(Some(NodeState::Dead(_))) => Some("its process died".to_owned()),
            Ok(None) => Some("it closed its iceoryx2 node".to_owned()),
            _ => None,
        }
    }
}

/// The four service names of the link to participant `participant`.
struct LinkNames {
    to_participant: ServiceName,
    to_participant_wake: ServiceName,
    to_coupler: ServiceName,
    to_coupler_wake: ServiceName,
}

impl LinkNames {
    fn new(participant: &str) -> Result<Self, String> {
        if participant.is_empty()
            || !participant
                .bytes()
                .all(|b| b.is_ascii_alphanumeric() || b == b'-' || b == b'_')
        {
            return Err(format!(
                "participant name {participant:?} is not letters, digits, '-' or '_'"
            ));
        }
        let name = |suffix: &str| {
            ServiceName::new(&format!("{participant}/{suffix}"))
                .map_err(|e| format!("service name for {participant}: {e:?}"))
        };
        Ok(Self {
            to_participant: name("to-participant")?,
            to_participant_wake: name("to-participant/wake")?,
            to_coupler: name("to-coupler")?,
            to_coupler_wake: name("to-coupler/wake")?,
        })
    }
}

/// The services of one direction.
struct Direction {
    data: DataService,
    wake: WakeService,
}

/// Both directions as seen from one end.
struct Services {
    outgoing: Direction,
    incoming: Direction,
}

/// A data service that never overwrites and holds one publisher and one subscriber.
fn data_builder(
    node: &Node<Ipc>,
    name: &ServiceName,
) -> iceoryx2::service::builder::publish_subscribe::Builder<[Record], WireHeader, Ipc> {
    node.service_builder(name)
        .publish_subscribe::<[Record]>()
        .user_header::<WireHeader>()
        .enable_safe_overflow(false)
        .history_size(0)
        .subscriber_max_buffer_size(BUFFER)
        .subscriber_max_borrowed_samples(1)
        .max_publishers(1)
        .max_subscribers(1)
        .max_nodes(2)
}

/// A wake-up service with one notifier and one listener.
fn wake_builder(
    node: &Node<Ipc>,
    name: &ServiceName,
) -> iceoryx2::service::builder::event::Builder<Ipc> {
    node.service_builder(name)
        .event()
        .max_notifiers(1)
        .max_listeners(1)
        .max_nodes(2)
}

/// A node of the run whose signal handling is off: the CLI installs its own ctrl-c
/// handler, and iceoryx2 must not take SIGINT/SIGTERM from it.
fn create_node(config: &Config, name: &str) -> Result<Node<Ipc>, String> {
    let node_name = NodeName::new(name).map_err(|e| format!("node name {name:?}: {e:?}"))?;
    NodeBuilder::new()
        .name(&node_name)
        .signal_handling_mode(SignalHandlingMode::Disabled)
        .config(config)
        .create::<Ipc>()
        .map_err(|e| format!("cannot create the iceoryx2 node {name:?}: {e:?}"))
}

/// Calls `attempt` until it yields a value, the partner is known gone, or `deadline`
/// has passed since `started`.
fn wait_until<T>(
    partner: &str,
    liveness: &mut Liveness,
    config: &Config,
    started: Instant,
    deadline: Duration,
    mut attempt: impl FnMut() -> Result<Option<T>, String>,
) -> Result<T, TransportError> {
    loop {
        match attempt() {
            Ok(Some(value)) => return Ok(value),
            Ok(None) => {}
            Err(reason) => {
                return Err(TransportError::Failed {
                    partner: partner.to_owned(),
                    reason,
                });
            }
        }
        if let Some(reason) = liveness.gone(config) {
            return Err(TransportError::PartnerGone {
                partner: partner.to_owned(),
                reason,
            });
        }
        if started.elapsed() >= deadline {
            return Err(TransportError::Timeout {
                partner: partner.to_owned(),
                waited: deadline,
            });
        }
        std::thread::sleep(CONNECT_POLL);
    }
}

/// One end of a coupler–participant link over iceoryx2. Messages are copied into and
/// out of shared memory, so a [`Message`] owns its records as with the thread
/// transport.
pub struct ShmChannel {
    partner: String,
    publisher: Publisher<Ipc, [Record], WireHeader>,
    notifier: Notifier<Ipc>,
    subscriber: Subscriber<Ipc, [Record], WireHeader>,
    listener: Listener<Ipc>,
    liveness: Liveness,
    /// Owns the ports above; declared last so that it goes after them.
    node: Node<Ipc>,
}

impl fmt::Debug for ShmChannel {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.debug_struct("ShmChannel")
            .field("partner", &self.partner)
            .field("node", self.node.name())
            .finish_non_exhaustive()
    }
}

impl ShmChannel {
    /// Coupler end for participant `participant` (a short name like `sph-solver`):
    /// creates the services, then waits up to `connect_deadline` until the participant
    /// has connected. `liveness` is asked during every wait (at least every
    /// `LIVENESS_POLL`) and returns Some(reason) once the participant is known dead,
    /// e.g. a closure over its `std::process::Child` calling `try_wait`, which also
    /// reaps it; a dead participant gives [`TransportError::PartnerGone`] at once.
    pub fn master(
        run: &ShmRun,
        participant: &str,
        liveness: Box<dyn FnMut() -> Option<String> + Send>,
        connect_deadline: Duration,
    ) -> Result<Self, TransportError> {
        let started = Instant::now();
        let failed = |reason| TransportError::Failed {
            partner: participant.to_owned(),
            reason,
        };
        let names = LinkNames::new(participant).map_err(failed)?;
        let node = create_node(&run.config, COUPLER).map_err(failed)?;
        let data = |name: &ServiceName| {
            data_builder(&node, name)
                .create()
                .map_err(|e| failed(format!("cannot create service {name}: {e:?}")))
        };
        let wake = |name: &ServiceName| {
            wake_builder(&node, name)
                .create()
                .map_err(|e| failed(format!("cannot create service {name}: {e:?}")))
        };
        let services = Services {
            outgoing: Direction {
                data: data(&names.to_participant)?,
                wake: wake(&names.to_participant_wake)?,
            },
            incoming: Direction {
                data: data(&names.to_coupler)?,
                wake: wake(&names.to_coupler_wake)?,
            },
        };
        let liveness = Liveness {
            node: None,
            process: liveness,
        };
        Self::connect(
            participant,
            node,
            services,
            liveness,
            started,
            connect_deadline,
        )
    }

    /// Participant end, in the child process: opens the services of run `prefix` for
    /// participant `participant`, waiting up to `connect_deadline` for the coupler to
    /// create them. The coupler counts as gone once this process has another parent
    /// (it was re-parented because the coupler died) or the coupler's node is dead.
    pub fn participant(
        prefix: &str,
        participant: &str,
        connect_deadline: Duration,
    ) -> Result<Self, TransportError> {
        let started = Instant::now();
        quiet_iceoryx2();
        let failed = |reason| TransportError::Failed {
            partner: COUPLER.to_owned(),
            reason,
        };
        let config = run_config(prefix).map_err(failed)?;
        let names = LinkNames::new(participant).map_err(failed)?;
        let node = create_node(&config, participant).map_err(failed)?;
        let parent = parent_id();
        let mut liveness = Liveness {
            node: None,
            process: Box::new(move || {
                (parent_id() != parent)
                    .then(|| format!("its process ({parent}) is no longer this one's parent"))
            }),
        };
        let mut open_data = |name: &ServiceName| {
            wait_until(
                COUPLER,
                &mut liveness,
                &config,
                started,
                connect_deadline,
                || match data_builder(&node, name).open() {
                    Ok(service) => Ok(Some(service)),
                    Err(PublishSubscribeOpenError::DoesNotExist) => Ok(None),
                    Err(e) => Err(format!("cannot open service {name}: {e:?}")),
                },
            )
        };
        let to_participant = open_data(&names.to_participant)?;
        let to_coupler = open_data(&names.to_coupler)?;
        let mut open_wake = |name: &ServiceName| {
            wait_until(
                COUPLER,
                &mut liveness,
                &config,
                started,
                connect_deadline,
                || match wake_builder(&node, name).open() {
                    Ok(service) => Ok(Some(service)),
                    Err(EventOpenError::DoesNotExist) => Ok(None),
                    Err(e) => Err(format!("cannot open service {name}: {e:?}")),
                },
            )
        };
        let services = Services {
            incoming: Direction {
                data: to_participant,
                wake: open_wake(&names.to_participant_wake)?,
            },
            outgoing: Direction {
                data: to_coupler,
                wake: open_wake(&names.to_coupler_wake)?,
            },
        };
        Self::connect(COUPLER, node, services, liveness, started, connect_deadline)
    }

    /// Creates this end's ports and waits until the partner's four ports show, so that
    /// no first message or wake-up goes to a port that does not exist yet (iceoryx2
    /// queues neither for ports created later).
    fn connect(
        partner: &str,
        node: Node<Ipc>,
        services: Services,
        mut liveness: Liveness,
        started: Instant,
        deadline: Duration,
    ) -> Result<Self, TransportError> {
        let failed = |reason| TransportError::Failed {
            partner: partner.to_owned(),
            reason,
        };
        let Services { outgoing, incoming } = services;
        // Receiving ports first: the partner waits for them before it may send.
        let subscriber = incoming
            .data
            .subscriber_builder()
            .buffer_size(BUFFER)
            .create()
            .map_err(|e| failed(format!("cannot create a subscriber: {e:?}")))?;
        let listener = incoming
            .wake
            .listener_builder()
            .create()
            .map_err(|e| failed(format!("cannot create a listener: {e:?}")))?;
        let publisher = outgoing
            .data
            .publisher_builder()
            .initial_max_slice_len(INITIAL_SLICE_LEN)
            .allocation_strategy(AllocationStrategy::PowerOfTwo)
            .max_loaned_samples(1)
            .backpressure_strategy(BackpressureStrategy::RetryUntilDelivered)
            .set_backpressure_handler(|info: &BackpressureInfo| {
                if info.elapsed_time < SEND_PATIENCE {
                    BackpressureAction::Retry
                } else {
                    BackpressureAction::DiscardDataAndFail
                }
            })
            .create()
            .map_err(|e| failed(format!("cannot create a publisher: {e:?}")))?;
        let notifier = outgoing
            .wake
            .notifier_builder()
            .create()
            .map_err(|e| failed(format!("cannot create a notifier: {e:?}")))?;
        let config = node.config().clone();
        let partner_node = wait_until(partner, &mut liveness, &config, started, deadline, || {
            let connected = outgoing.data.dynamic_config().number_of_subscribers() == 1
                && outgoing.wake.dynamic_config().number_of_listeners() == 1
                && incoming.data.dynamic_config().number_of_publishers() == 1
                && incoming.wake.dynamic_config().number_of_notifiers() == 1;
            let mut node = None;
            if connected {
                incoming.data.dynamic_config().list_publishers(|details| {
                    node = Some(details.node_id);
                    CallbackProgression::Stop
                });
            }
            Ok(node)
        })?;
        liveness.node = Some(partner_node);
        Ok(Self {
            partner: partner.to_owned(),
            publisher,
            notifier,
            subscriber,
            listener,
            liveness,
            node,
        })
    }

    fn failed(&self, reason: String) -> TransportError {
        TransportError::Failed {
            partner: self.partner.clone(),
            reason,
        }
    }

    /// [`TransportError::PartnerGone`] if the partner is known to be gone.
    fn gone(&mut self) -> Option<TransportError> {
        let reason = self.liveness.gone(self.node.config())?;
        Some(TransportError::PartnerGone {
            partner: self.partner.clone(),
            reason,
        })
    }

    /// The next unread message, if any.
    fn take(&self) -> Result<Option<Message>, TransportError> {
        match self.subscriber.receive() {
            Ok(Some(sample)) => Ok(Some(Message {
                header: sample.user_header().header,
                records: sample.payload().to_vec(),
            })),
            Ok(None) => Ok(None),
            Err(e) => Err(self.failed(format!("cannot read a message: {e:?}"))),
        }
    }
}

impl Channel for ShmChannel {
    fn partner(&self) -> &str {
        &self.partner
    }

    /// Copies `message` into shared memory unchanged (header included, whatever its
    /// protocol version) and wakes the partner. The sample must reach exactly the one
    /// subscriber; a full buffer is retried for `SEND_PATIENCE` (1 s), never overwritten.
    fn send(&mut self, message: Message) -> Result<(), TransportError> {
        let count = message.records.len();
        let sample = match self.publisher.loan_slice_uninit(count) {
            Ok(sample) => sample,
            Err(e) => {
                let e = self.failed(format!("cannot loan memory for {count} records: {e:?}"));
                return Err(self.gone().unwrap_or(e));
            }
        };
        let mut sample = sample.write_from_slice(&message.records);
        sample.user_header_mut().header = message.header;
        let delivered = match sample.send() {
            Ok(delivered) => delivered,
            Err(SendError::UnableToDeliver) => {
                let e = TransportError::Timeout {
                    partner: self.partner.clone(),
                    waited: SEND_PATIENCE,
                };
                return Err(self.gone().unwrap_or(e));
            }
            Err(e) => {
                let e = self.failed(format!("cannot send: {e:?}"));
                return Err(self.gone().unwrap_or(e));
            }
        };
        let woken = match self.notifier.notify() {
            Ok(woken) => woken,
            Err(e) => {
                let e = self.failed(format!("cannot wake it: {e:?}"));
                return Err(self.gone().unwrap_or(e));
            }
        };
        if delivered != 1 || woken != 1 {
            let e = TransportError::PartnerGone {
                partner: self.partner.clone(),
                reason: "it closed its end of the link".to_owned(),
            };
            return Err(self.gone().unwrap_or(e));
        }
        Ok(())
    }

    fn receive(&mut self, deadline: Duration) -> Result<Message, TransportError> {
        let started = Instant::now();
        let mut last_check = started;
        loop {
            if let Some(message) = self.take()? {
                return Ok(message);
            }
            let now = Instant::now();
            let waited = now - started;
            if now - last_check >= LIVENESS_POLL || waited >= deadline {
                if let Some(gone) = self.gone() {
                    // A message sent just before the partner went still counts.
                    return self.take()?.ok_or(gone);
                }
                last_check = now;
            }
            if waited >= deadline {
                return Err(TransportError::Timeout {
                    partner: self.partner.clone(),
                    waited: deadline,
                });
            }
            match self
                .listener
                .timed_wait(|_| {}, (deadline - waited).min(LIVENESS_POLL))
            {
                // A signal (the CLI's ctrl-c) only ends this nap; the CLI decides.
                Ok(_) | Err(ListenerWaitError::InterruptSignal) => {}
                Err(e) => {
                    let e = self.failed(format!("cannot wait for a wake-up: {e:?}"));
                    return Err(self.gone().unwrap_or(e));
                }
            }
        }
    }
}

/// The `participant` subcommand of a solver: connects to run `prefix` as `name`, serves
/// `participant` until the coupler says `Finalise` (or something fails), and closes
/// this process's iceoryx2 node. `deadline` bounds the connection and every wait for
/// the coupler's next message.
pub fn serve_over_shm(
    participant: &mut dyn Participant,
    prefix: &str,
    name: &str,
    deadline: Duration,
) -> Result<(), ServeError> {
    let mut channel = ShmChannel::participant(prefix, name, deadline)?;
    serve(participant, &mut channel, deadline)
}
