//! Out-of-process FMU hosting (`exocosim run --isolate`), after libcosim's and ecos's
//! `proxyfmu`: an FMU instance runs in a child process (`exocosim fmu-host`, see [`host`])
//! and the master talks to it over two pipes ([`protocol`]).
//!
//! A segfault, `abort()`, `exit()` or an endless loop inside the FMU then ends or stalls
//! only the child. [`ProxyInstance`] turns that into an [`FmuError`] naming the component,
//! the FMI call, the simulation time of a `doStep` and the signal or exit status (or the
//! `--call-timeout` that expired, after which the child is killed), so the master returns
//! a clean error and writes and closes its results as after any FMU error.
//!
//! To the rest of the master a proxy is just another [`CoSimInstance`]: [`IsolatingLoader`]
//! is a [`ModelLoader`] whose models decide per component (by instance name) whether to
//! instantiate in process or in a child, from an [`IsolationPolicy`] built from
//! `--isolate`, `--isolate-component NAME` and the SSD annotation
//! `<ssc:Annotation type="org.exocosim"><exocosim isolate="true"/></ssc:Annotation>`.
//! The master process never loads an isolated FMU's binary: it reads only the
//! modelDescription; the child loads the binary from the directory the master unpacked.

pub mod host;
pub mod protocol;

use std::collections::HashSet;
use std::io::Write;
use std::path::{Path, PathBuf};
use std::process::{Child, ChildStdin, ChildStdout, Command, Stdio};
use std::sync::Arc;
use std::time::{Duration, Instant};

use protocol::{Op, Reader, Writer};

use crate::import::Fmu;
use crate::instance::{CoSimInstance, FmuError, SavedState, StepOutcome};
use crate::model_description::{FmiVersion, ModelDescription};
use crate::system::{Model, ModelLoader, System, SystemError};

/// The first argument that turns the `exocosim` binary into an FMU host (hidden from
/// `--help`: only the master starts it).
pub const HOST_SUBCOMMAND: &str = "fmu-host";

/// Which components run in a child process, and how long one FMI call may take there.
#[derive(Debug, Clone, Default)]
pub struct IsolationPolicy {
    /// Every component (`--isolate`).
    pub all: bool,
    /// Components by (hierarchical) name (`--isolate-component`, SSD annotations).
    pub components: HashSet<String>,
    /// Longest time one call may take in the child before it is killed
    /// (`--call-timeout`); `None` waits forever.
    pub call_timeout: Option<Duration>,
    /// How to start the host process; `None` = [`HostCommand::default_for_this_process`].
    pub host: Option<HostCommand>,
}

impl IsolationPolicy {
    pub fn isolates(&self, component: &str) -> bool {
        self.all || self.components.contains(component)
    }
}

/// The program (and leading arguments) that serves the host protocol on stdin/stdout.
#[derive(Debug, Clone)]
pub struct HostCommand {
    pub program: PathBuf,
    pub args: Vec<String>,
}

impl HostCommand {
    /// `EXOCOSIM_FMU_HOST` if set (a program serving the protocol, e.g. the
    /// `exocosim-fmu-host` binary), else this executable with the hidden subcommand
    /// `fmu-host`.
    pub fn default_for_this_process() -> Result<HostCommand, String> {
        if let Some(p) = std::env::var_os("EXOCOSIM_FMU_HOST") {
            return Ok(HostCommand {
                program: PathBuf::from(p),
                args: Vec::new(),
            });
        }
        let exe = std::env::current_exe()
            .map_err(|e| format!("cannot find the exocosim executable to host the FMU: {e}"))?;
        Ok(HostCommand {
            program: exe,
            args: vec![HOST_SUBCOMMAND.into()],
        })
    }
}

/// Reads `path` (`.fmu`, `.ssd`, `.ssp`) and binds it with an [`IsolatingLoader`].
/// Components the SSD annotates with `isolate="true"` are added to `policy`.
pub fn load_system(path: &Path, policy: IsolationPolicy) -> Result<System, SystemError> {
    load_system_with(path, policy, &mut crate::system::FmuLoader)
}

/// What `exocosim run` calls: like [`crate::system::load`] with `loader`, unless `policy`
/// or the SSD's annotations ask for isolation; then the FMUs are loaded by an
/// [`IsolatingLoader`] (`loader` is not used: isolation needs real FMU files).
pub fn load_system_with(
    path: &Path,
    mut policy: IsolationPolicy,
    loader: &mut dyn ModelLoader,
) -> Result<System, SystemError> {
    let spec = crate::ssp::load(path)?;
    policy.components.extend(
        spec.components
            .iter()
            .filter(|c| c.isolate)
            .map(|c| c.name.clone()),
    );
    if policy.all || !policy.components.is_empty() {
        let mut isolating = IsolatingLoader::new(policy);
        System::from_spec(spec, &mut isolating)
    } else {
        System::from_spec(spec, loader)
    }
}

/// A [`ModelLoader`] for FMU files whose models instantiate in a child process for the
/// components the policy names, and in process otherwise.
pub struct IsolatingLoader {
    policy: Arc<IsolationPolicy>,
}

impl IsolatingLoader {
    pub fn new(policy: IsolationPolicy) -> IsolatingLoader {
        IsolatingLoader {
            policy: Arc::new(policy),
        }
    }
}

impl ModelLoader for IsolatingLoader {
    fn load(&mut self, path: &Path) -> Result<Arc<dyn Model>, String> {
        if !path.exists() {
            return Err(format!("FMU file not found: {}", path.display()));
        }
        let fmu = Fmu::load(path).map_err(|e| e.to_string())?;
        Ok(Arc::new(IsolatableFmu {
            fmu: Arc::new(fmu),
            policy: Arc::clone(&self.policy),
        }))
    }
}

/// An opened FMU plus the isolation policy deciding where each instance runs.
pub struct IsolatableFmu {
    fmu: Arc<Fmu>,
    policy: Arc<IsolationPolicy>,
}

impl Model for IsolatableFmu {
    fn model_description(&self) -> &ModelDescription {
        self.fmu.model_description()
    }
    fn instantiate(
        &self,
        instance_name: &str,
        logging_on: bool,
    ) -> Result<Box<dyn CoSimInstance>, FmuError> {
        if self.policy.isolates(instance_name) {
            let host = match &self.policy.host {
                Some(h) => h.clone(),
                None => {
                    HostCommand::default_for_this_process().map_err(|message| FmuError::Other {
                        instance: instance_name.to_string(),
                        message,
                    })?
                }
            };
            Ok(Box::new(ProxyInstance::spawn(
                Arc::clone(&self.fmu),
                instance_name,
                logging_on,
                &host,
                self.policy.call_timeout,
            )?))
        } else {
            self.fmu.instantiate(instance_name, logging_on)
        }
    }
}

/// What ended the child, once it is gone.
#[derive(Debug, Clone)]
enum Gone {
    /// Described once (signal, exit status or timeout); later calls repeat it.
    Dead(String),
}

/// A [`CoSimInstance`] whose FMU runs in a child process.
pub struct ProxyInstance {
    name: String,
    fmu: Arc<Fmu>,
    fmi3: bool,
    child: Child,
    /// `None` once closed (on drop), which tells the host to free the instance and exit.
    to_child: Option<ChildStdin>,
    from_child: ChildStdout,
    timeout: Option<Duration>,
    w: Writer,
    reply: Vec<u8>,
    gone: Option<Gone>,
}

impl ProxyInstance {
    /// Starts the host, has it load the FMU from the directory the master unpacked and
    /// instantiate it.
    pub fn spawn(
        fmu: Arc<Fmu>,
        instance_name: &str,
        logging_on: bool,
        host: &HostCommand,
        timeout: Option<Duration>,
    ) -> Result<ProxyInstance, FmuError> {
        let other = |message: String| FmuError::Other {
            instance: instance_name.to_string(),
            message,
        };
        let mut child = Command::new(&host.program)
            .args(&host.args)
            .stdin(Stdio::piped())
            .stdout(Stdio::piped())
            .stderr(Stdio::inherit())
            .spawn()
            .map_err(|e| {
                other(format!(
                    "cannot start the FMU host process {}: {e}",
                    host.program.display()
                ))
            })?;
        share_cpu_with_master(child.id());
        let to_child = child.stdin.take().expect("piped stdin");
        let from_child = child.stdout.take().expect("piped stdout");
        let mut p = ProxyInstance {
            name: instance_name.to_string(),
            fmi3: fmu.model_description().fmi_version == FmiVersion::Fmi3,
            fmu,
            child,
            to_child: Some(to_child),
            from_child,
            timeout,
            w: Writer::default(),
            reply: Vec::new(),
            gone: None,
        };
        let root = std::path::absolute(p.fmu.root())
            .unwrap_or_else(|_| p.fmu.root().to_path_buf())
            .to_string_lossy()
            .into_owned();
        p.w.start(Op::Instantiate as u8);
        p.w.str(&root);
        p.w.str(instance_name);
        p.w.u8(u8::from(logging_on));
        p.call(Op::Instantiate, None)?;
        Ok(p)
    }

    /// Process id of the host (for tests that kill it from outside).
    pub fn host_pid(&self) -> u32 {
        self.child.id()
    }

    /// Sends the request in `self.w` and waits for the reply; the reply's payload is left
    /// in `self.reply` (after the status byte). `time` is the `doStep` time, for messages.
    fn call(&mut self, op: Op, time: Option<f64>) -> Result<(), FmuError> {
        let function = op.fmi_function(self.fmi3);
        if let Some(Gone::Dead(why)) = &self.gone {
            return Err(FmuError::Other {
                instance: self.name.clone(),
                message: format!("{function} not called: the FMU host process is gone ({why})"),
            });
        }
        let deadline = self.timeout.map(|t| Instant::now() + t);
        let sent = match self.to_child.as_mut() {
            Some(pipe) => pipe.write_all(self.w.finish()).and_then(|()| pipe.flush()),
            None => Err(std::io::ErrorKind::BrokenPipe.into()),
        };
        let received =
            sent.and_then(|()| read_reply(&mut self.from_child, &mut self.reply, deadline));
        match received {
            Ok(()) => {
                if self.reply.first() == Some(&0) {
                    Ok(())
                } else {
                    let message = String::from_utf8_lossy(&self.reply[1..]).into_owned();
                    // The host's messages already start with the instance name.
                    let message = message
                        .strip_prefix(&format!("{}: ", self.name))
                        .map(str::to_string)
                        .unwrap_or(message);
                    Err(FmuError::Other {
                        instance: self.name.clone(),
                        message,
                    })
                }
            }
            Err(e) => {
                let at = time.map(|t| format!(" at t = {t} s")).unwrap_or_default();
                let why = if e.kind() == std::io::ErrorKind::TimedOut {
                    let _ = self.child.kill();
                    let _ = self.child.wait();
                    format!(
                        "{function}{at} did not return within {:?} (--call-timeout); the FMU host process was killed",
                        self.timeout.unwrap_or_default()
                    )
                } else {
                    format!("the FMU crashed in {function}{at}: {}", self.exit_reason())
                };
                self.gone = Some(Gone::Dead(why.clone()));
                Err(FmuError::Other {
                    instance: self.name.clone(),
                    message: why,
                })
            }
        }
    }

    /// Waits briefly for the dead child and describes how it ended.
    fn exit_reason(&mut self) -> String {
        let deadline = Instant::now() + Duration::from_secs(2);
        loop {
            match self.child.try_wait() {
                Ok(Some(status)) => return describe_exit(status),
                Ok(None) if Instant::now() < deadline => {
                    std::thread::sleep(Duration::from_millis(2))
                }
                Ok(None) => {
                    let _ = self.child.kill();
                    let _ = self.child.wait();
                    return "the host process stopped answering and was killed".into();
                }
                Err(e) => return format!("cannot get its exit status: {e}"),
            }
        }
    }

    fn simple(&mut self, op: Op) -> Result<(), FmuError> {
        self.w.start(op as u8);
        self.call(op, None)
    }

    fn payload(&self) -> Reader<'_> {
        Reader::new(&self.reply[1..])
    }

    fn decode_err(&self, e: std::io::Error) -> FmuError {
        FmuError::Other {
            instance: self.name.clone(),
            message: format!("malformed reply from the FMU host: {e}"),
        }
    }
}

/// Pins the host to the CPU the master runs on. Master and host never run at the same time
/// (every call is a synchronous round trip), and waking a process that sleeps on another
/// CPU costs tens of microseconds on virtual machines: `systems/sea_wall.ssd` with its three
/// FMUs isolated took 440 µs per macro step with the hosts free to run anywhere and 35 µs
/// with them on the master's CPU (2-vCPU VM, `benches/hostile.rs`). The master itself is not
/// pinned; the scheduler's wake-affinity keeps it near the hosts it talks to.
#[cfg(target_os = "linux")]
fn share_cpu_with_master(pid: u32) {
    // SAFETY: sched_getcpu has no preconditions.
    let cpu = unsafe { libc::sched_getcpu() };
    if cpu < 0 {
        return;
    }
    // SAFETY: a zeroed cpu_set_t is the empty set.
    let mut set: libc::cpu_set_t = unsafe { std::mem::zeroed() };
    // SAFETY: `cpu` is a valid CPU index returned by the kernel, inside the set's size.
    unsafe { libc::CPU_SET(cpu as usize, &mut set) };
    // SAFETY: `set` is a valid cpu_set_t of the size passed; `pid` is our own child. A
    // failure only leaves the default placement.
    let _ = unsafe {
        libc::sched_setaffinity(
            pid as libc::pid_t,
            std::mem::size_of::<libc::cpu_set_t>(),
            &set,
        )
    };
}

#[cfg(not(target_os = "linux"))]
fn share_cpu_with_master(_pid: u32) {}

/// Human-readable end of a process: `killed by signal 11 (SIGSEGV)` or `exited with
/// status 3`.
pub fn describe_exit(status: std::process::ExitStatus) -> String {
    #[cfg(unix)]
    {
        use std::os::unix::process::ExitStatusExt;
        if let Some(sig) = status.signal() {
            return format!("killed by signal {sig} ({})", signal_name(sig));
        }
    }
    match status.code() {
        Some(code) => format!("the host process exited with status {code}"),
        None => "the host process ended".into(),
    }
}

/// The conventional name of a POSIX signal number.
pub fn signal_name(sig: i32) -> &'static str {
    #[cfg(unix)]
    {
        match sig {
            libc::SIGSEGV => "SIGSEGV",
            libc::SIGABRT => "SIGABRT",
            libc::SIGBUS => "SIGBUS",
            libc::SIGFPE => "SIGFPE",
            libc::SIGILL => "SIGILL",
            libc::SIGKILL => "SIGKILL",
            libc::SIGTERM => "SIGTERM",
            libc::SIGINT => "SIGINT",
            libc::SIGPIPE => "SIGPIPE",
            libc::SIGTRAP => "SIGTRAP",
            libc::SIGSYS => "SIGSYS",
            _ => "another signal",
        }
    }
    #[cfg(not(unix))]
    {
        let _ = sig;
        "a signal"
    }
}

/// Reads one reply frame, waiting at most until `deadline` (poll on the pipe).
fn read_reply(
    from: &mut ChildStdout,
    buf: &mut Vec<u8>,
    deadline: Option<Instant>,
) -> std::io::Result<()> {
    let mut len = [0u8; 4];
    read_exact_until(from, &mut len, deadline)?;
    let len = u32::from_le_bytes(len) as usize;
    if len == 0 || len > protocol::MAX_FRAME {
        return Err(std::io::Error::new(
            std::io::ErrorKind::InvalidData,
            format!("bad frame length {len}"),
        ));
    }
    buf.resize(len, 0);
    read_exact_until(from, buf, deadline)
}

fn read_exact_until(
    from: &mut ChildStdout,
    mut buf: &mut [u8],
    deadline: Option<Instant>,
) -> std::io::Result<()> {
    use std::io::Read;
    while !buf.is_empty() {
        if let Some(d) = deadline {
            wait_readable(from, d)?;
        }
        match from.read(buf) {
            Ok(0) => return Err(std::io::ErrorKind::UnexpectedEof.into()),
            Ok(n) => buf = &mut buf[n..],
            Err(e) if e.kind() == std::io::ErrorKind::Interrupted => {}
            Err(e) => return Err(e),
        }
    }
    Ok(())
}

#[cfg(unix)]
fn wait_readable(from: &ChildStdout, deadline: Instant) -> std::io::Result<()> {
    use std::os::fd::AsRawFd;
    loop {
        let left = deadline.saturating_duration_since(Instant::now());
        if left.is_zero() {
            return Err(std::io::ErrorKind::TimedOut.into());
        }
        let mut pfd = libc::pollfd {
            fd: from.as_raw_fd(),
            events: libc::POLLIN,
            revents: 0,
        };
        let ms = i32::try_from(left.as_millis().max(1)).unwrap_or(i32::MAX);
        // SAFETY: one valid pollfd for a descriptor this process owns.
        let r = unsafe { libc::poll(&mut pfd, 1, ms) };
        if r > 0 {
            return Ok(()); // readable, or hung up: the read reports which
        }
        if r < 0 {
            let e = std::io::Error::last_os_error();
            if e.kind() != std::io::ErrorKind::Interrupted {
                return Err(e);
            }
        }
    }
}

#[cfg(not(unix))]
fn wait_readable(_from: &ChildStdout, _deadline: Instant) -> std::io::Result<()> {
    Ok(()) // no timeout without poll(); the call blocks
}

impl Drop for ProxyInstance {
    fn drop(&mut self) {
        // Closing the request pipe makes the host free the instance and exit; a host that
        // does not within two seconds is killed.
        drop(self.to_child.take());
        if self.gone.is_none() {
            let deadline = Instant::now() + Duration::from_secs(2);
            loop {
                match self.child.try_wait() {
                    Ok(Some(_)) => return,
                    Ok(None) if Instant::now() < deadline => {
                        std::thread::sleep(Duration::from_millis(1))
                    }
                    _ => break,
                }
            }
        }
        let _ = self.child.kill();
        let _ = self.child.wait();
    }
}

impl CoSimInstance for ProxyInstance {
    fn instance_name(&self) -> &str {
        &self.name
    }
    fn model_description(&self) -> &ModelDescription {
        self.fmu.model_description()
    }

    fn set_real(&mut self, vrs: &[u32], values: &[f64]) -> Result<(), FmuError> {
        self.w.start(Op::SetReal as u8);
        self.w.u32s(vrs);
        self.w.f64s(values);
        self.call(Op::SetReal, None)
    }
    fn get_real(&mut self, vrs: &[u32], values: &mut [f64]) -> Result<(), FmuError> {
        self.w.start(Op::GetReal as u8);
        self.w.u32s(vrs);
        self.call(Op::GetReal, None)?;
        let mut r = Reader::new(&self.reply[1..]);
        r.f64s_into(values).map_err(|e| self.decode_err(e))
    }
    fn set_integer(&mut self, vrs: &[u32], values: &[i64]) -> Result<(), FmuError> {
        self.w.start(Op::SetInteger as u8);
        self.w.u32s(vrs);
        self.w.i64s(values);
        self.call(Op::SetInteger, None)
    }
    fn get_integer(&mut self, vrs: &[u32], values: &mut [i64]) -> Result<(), FmuError> {
        self.w.start(Op::GetInteger as u8);
        self.w.u32s(vrs);
        self.call(Op::GetInteger, None)?;
        let got = self.payload().i64s().map_err(|e| self.decode_err(e))?;
        copy_exact(&self.name, &got, values)
    }
    fn set_boolean(&mut self, vrs: &[u32], values: &[bool]) -> Result<(), FmuError> {
        self.w.start(Op::SetBoolean as u8);
        self.w.u32s(vrs);
        self.w.bools(values);
        self.call(Op::SetBoolean, None)
    }
    fn get_boolean(&mut self, vrs: &[u32], values: &mut [bool]) -> Result<(), FmuError> {
        self.w.start(Op::GetBoolean as u8);
        self.w.u32s(vrs);
        self.call(Op::GetBoolean, None)?;
        let got = self.payload().bools().map_err(|e| self.decode_err(e))?;
        copy_exact(&self.name, &got, values)
    }
    fn set_string(&mut self, vrs: &[u32], values: &[String]) -> Result<(), FmuError> {
        self.w.start(Op::SetString as u8);
        self.w.u32s(vrs);
        self.w.strs(values);
        self.call(Op::SetString, None)
    }
    fn get_string(&mut self, vrs: &[u32], values: &mut [String]) -> Result<(), FmuError> {
        self.w.start(Op::GetString as u8);
        self.w.u32s(vrs);
        self.call(Op::GetString, None)?;
        let got = self.payload().strs().map_err(|e| self.decode_err(e))?;
        copy_exact(&self.name, &got, values)
    }

    fn enter_initialization_mode(
        &mut self,
        start_time: f64,
        stop_time: Option<f64>,
        tolerance: Option<f64>,
    ) -> Result<(), FmuError> {
        self.w.start(Op::EnterInitializationMode as u8);
        self.w.f64(start_time);
        self.w.u8(u8::from(stop_time.is_some()));
        self.w.f64(stop_time.unwrap_or(0.0));
        self.w.u8(u8::from(tolerance.is_some()));
        self.w.f64(tolerance.unwrap_or(0.0));
        self.call(Op::EnterInitializationMode, Some(start_time))
    }
    fn exit_initialization_mode(&mut self) -> Result<(), FmuError> {
        self.simple(Op::ExitInitializationMode)
    }
    fn do_step(&mut self, current_time: f64, step_size: f64) -> Result<StepOutcome, FmuError> {
        self.w.start(Op::DoStep as u8);
        self.w.f64(current_time);
        self.w.f64(step_size);
        self.call(Op::DoStep, Some(current_time))?;
        match self.payload().u8().map_err(|e| self.decode_err(e))? {
            0 => Ok(StepOutcome::Completed),
            1 => Ok(StepOutcome::Discarded),
            _ => Ok(StepOutcome::Terminate),
        }
    }
    fn terminate(&mut self) -> Result<(), FmuError> {
        self.simple(Op::Terminate)
    }
    fn reset(&mut self) -> Result<(), FmuError> {
        self.simple(Op::Reset)
    }

    fn can_save_state(&self) -> bool {
        self.fmu
            .model_description()
            .co_simulation
            .as_ref()
            .is_some_and(|c| c.can_get_and_set_fmu_state)
    }
    fn save_state(&mut self) -> Result<SavedState, FmuError> {
        self.simple(Op::SaveState)?;
        let id = self.payload().u64().map_err(|e| self.decode_err(e))?;
        Ok(SavedState(id as usize))
    }
    fn restore_state(&mut self, state: SavedState) -> Result<(), FmuError> {
        self.w.start(Op::RestoreState as u8);
        self.w.u64(state.0 as u64);
        self.call(Op::RestoreState, None)
    }
    fn free_state(&mut self, state: SavedState) -> Result<(), FmuError> {
        self.w.start(Op::FreeState as u8);
        self.w.u64(state.0 as u64);
        self.call(Op::FreeState, None)
    }
    fn serialize_state(&mut self, state: SavedState) -> Result<Vec<u8>, FmuError> {
        self.w.start(Op::SerializeState as u8);
        self.w.u64(state.0 as u64);
        self.call(Op::SerializeState, None)?;
        self.payload().bytes().map_err(|e| self.decode_err(e))
    }
    fn deserialize_state(&mut self, bytes: &[u8]) -> Result<SavedState, FmuError> {
        self.w.start(Op::DeserializeState as u8);
        self.w.bytes(bytes);
        self.call(Op::DeserializeState, None)?;
        let id = self.payload().u64().map_err(|e| self.decode_err(e))?;
        Ok(SavedState(id as usize))
    }
}

fn copy_exact<T: Clone>(name: &str, got: &[T], out: &mut [T]) -> Result<(), FmuError> {
    if got.len() != out.len() {
        return Err(FmuError::Other {
            instance: name.to_string(),
            message: format!(
                "the FMU host returned {} values for {} value references",
                got.len(),
                out.len()
            ),
        });
    }
    out.clone_from_slice(got);
    Ok(())
}
