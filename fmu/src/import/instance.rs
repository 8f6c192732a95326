//! One instance of an imported FMU: a safe wrapper over the fmi2 C functions, and (through
//! the same [`Instance`] API) over the fmi3 ones (`fmi3::instance`).
//!
//! Every call checks the status: `fmi2OK` and `fmi2Warning` succeed (warnings stay in the
//! instance's log), anything else is an [`Error::Call`] naming the file, the instance, the
//! function, the status, the time and the FMU's last log messages. After `fmi2Fatal` no
//! further call is made (not even `fmi2FreeInstance`, as the standard requires).

use std::cell::{Cell, RefCell};
use std::collections::VecDeque;
use std::ffi::{CStr, CString};
use std::os::raw::{c_char, c_int, c_void};
use std::sync::{Arc, Mutex};

use super::error::{Error, Result};
use super::ffi::{self, *};
use super::fmi3::instance::Instance3;
use super::fmu::{Fmu, Interface};
use super::guard;
use super::library::FmuLibrary;

/// Options of [`Fmu::instantiate`].
#[derive(Clone, Debug, Default)]
pub struct InstanceOptions {
    /// Ask the FMU to log (`loggingOn`); messages are kept in the instance's log.
    pub logging: bool,
    /// Echo the FMU's messages to standard error as they arrive.
    pub echo_log: bool,
    /// `visible` argument of `fmi2Instantiate`.
    pub visible: bool,
}

/// One message logged by the FMU.
#[derive(Clone, Debug, PartialEq)]
pub struct LogMessage {
    /// The status it was logged with (an fmi2Status value).
    pub status: i32,
    /// The category.
    pub category: String,
    /// The formatted text.
    pub message: String,
}

/// The instance's log: the last messages (bounded), shared with the logger callback (FMI
/// 2.0: through the C shim; FMI 3.0: directly).
#[derive(Default)]
pub(crate) struct LogState {
    messages: Mutex<VecDeque<LogMessage>>,
    echo: bool,
    label: String,
}

const LOG_KEEP: usize = 200;

impl LogState {
    pub(crate) fn new(label: &str, echo: bool) -> Self {
        LogState {
            messages: Mutex::new(VecDeque::new()),
            echo,
            label: label.to_string(),
        }
    }

    /// Keeps `m` (echoed to standard error when asked, with its status named `status`).
    pub(crate) fn push(&self, m: LogMessage, status: &str) {
        if self.echo {
            eprintln!("[{}] {status} {}: {}", self.label, m.category, m.message);
        }
        let mut q = self.messages.lock().unwrap_or_else(|e| e.into_inner());
        if q.len() >= LOG_KEEP {
            q.pop_front();
        }
        q.push_back(m);
    }

    /// Forgets the messages kept.
    pub(crate) fn clear(&self) {
        self.messages
            .lock()
            .unwrap_or_else(|e| e.into_inner())
            .clear();
    }

    /// The messages kept.
    pub(crate) fn messages(&self) -> Vec<LogMessage> {
        self.messages
            .lock()
            .map(|q| q.iter().cloned().collect())
            .unwrap_or_default()
    }

    /// The texts of the messages kept.
    pub(crate) fn lines(&self) -> Vec<String> {
        self.messages().into_iter().map(|m| m.message).collect()
    }

    /// The last `n` messages as `category: text`.
    pub(crate) fn last_lines(&self, n: usize) -> Vec<String> {
        let all = self.messages();
        all[all.len().saturating_sub(n)..]
            .iter()
            .map(|m| format!("{}: {}", m.category, m.message))
            .collect()
    }
}

unsafe extern "C" fn log_sink(
    context: *mut c_void,
    _instance: *const c_char,
    status: c_int,
    category: *const c_char,
    message: *const c_char,
) {
    let _ = std::panic::catch_unwind(|| {
        if context.is_null() {
            return;
        }
        // SAFETY: `context` is the `LogState` boxed in the instance, which outlives every
        // call into the FMU (the FMU may log only during calls, or from fmi2FreeInstance,
        // which runs before the box is dropped).
        let state = unsafe { &*(context as *const LogState) };
        let text = |p: *const c_char| {
            if p.is_null() {
                String::new()
            } else {
                // SAFETY: the shim passes NUL-terminated strings (its own buffer or the FMU's).
                unsafe { CStr::from_ptr(p) }.to_string_lossy().into_owned()
            }
        };
        let m = LogMessage {
            status,
            category: text(category),
            message: text(message),
        };
        state.push(m, ffi::status_name(status));
    });
}

extern "C" {
    fn calloc(n: usize, size: usize) -> *mut c_void;
    fn free(p: *mut c_void);
}

unsafe extern "C" fn fmu_calloc(n: usize, size: usize) -> *mut c_void {
    // SAFETY: plain C calloc, as the standard's callbacks expect.
    unsafe { calloc(n, size) }
}

unsafe extern "C" fn fmu_free(p: *mut c_void) {
    // SAFETY: `p` was allocated by `fmu_calloc` (or is NULL), as the standard requires.
    unsafe { free(p) }
}

/// A saved FMU state (`fmi2FMUstate`), freed with the instance's `fmi2FreeFMUstate` when
/// dropped through [`Instance::free_state`].
pub struct FmuState {
    pub(crate) ptr: fmi2FMUstate,
    /// The time it was saved at.
    pub time: f64,
}

/// An instance of an FMU (FMI 2.0 or FMI 3.0, one API). `Send` but not `Sync`: FMI lets
/// an instance be called from any thread, one call at a time (different instances may be
/// called from different threads at once, unless the FMU says
/// `canBeInstantiatedOnlyOncePerProcess`, see [`Fmu::thread_safe`]).
pub struct Instance {
    imp: Imp,
}

enum Imp {
    V2(Instance2),
    V3(Box<Instance3>),
}

// SAFETY: the raw pointers are the FMU's instance and the callbacks' environment, owned by
// this wrapper; FMI 2.0 allows calling an instance from any thread as long as calls do not
// overlap, which `&self`/`&mut self` through a non-`Sync` type ensures. The other fields are
// `Send` (`Cell`/`RefCell` values, `Arc`s of `Sync` data, the log behind a mutex).
unsafe impl Send for Instance2 {}

// SAFETY: an FMU state belongs to its instance's FMU, which may be called from any thread.
unsafe impl Send for FmuState {}

/// An instance of an FMI 2.0 FMU.
pub(crate) struct Instance2 {
    c: fmi2Component,
    lib: Arc<FmuLibrary>,
    fmu: Arc<Fmu>,
    interface: Interface,
    name: String,
    label: String,
    time: Cell<f64>,
    fatal: Cell<bool>,
    terminated: Cell<bool>,
    // Kept alive for the FMU, which may hold pointers to them.
    _callbacks: Box<fmi2CallbackFunctions>,
    _env: Box<LogEnvironment>,
    log: Box<LogState>,
    _strings: Vec<CString>,
    scratch_i: RefCell<Vec<fmi2Integer>>,
}

macro_rules! call {
    ($self:ident, $name:literal, $f:expr, ($($arg:expr),*)) => {{
        if $self.fatal.get() {
            return Err($self.error($name, ffi::FATAL));
        }
        guard::enter($name, &$self.label);
        // SAFETY: `$f` is the FMU's function of that name, resolved from the library that
        // `self.lib` keeps loaded; `self.c` is the live instance it returned; the argument
        // pointers are valid for the sizes passed (checked by the callers' slice lengths).
        let status = unsafe { ($f)($($arg),*) };
        guard::leave();
        $self.check($name, status)
    }};
}

impl Instance {
    pub(crate) fn new(
        fmu: Arc<Fmu>,
        name: &str,
        interface: Interface,
        options: &InstanceOptions,
    ) -> Result<Self> {
        let imp = match fmu.view3() {
            Some(view) => Imp::V3(Box::new(Instance3::new(
                fmu.clone(),
                view,
                name,
                interface,
                options,
            )?)),
            None => Imp::V2(Instance2::new(fmu, name, interface, options)?),
        };
        Ok(Instance { imp })
    }

    /// The FMI version of the instance's FMU (2 or 3).
    pub fn fmi_version(&self) -> u8 {
        match self.imp {
            Imp::V2(_) => 2,
            Imp::V3(_) => 3,
        }
    }
}

/// The methods of [`Instance`], forwarded to the version's wrapper.
macro_rules! forward {
    ($($(#[$doc:meta])* fn $name:ident(&self $(, $arg:ident: $t:ty)*) -> $ret:ty;)*) => {
        impl Instance {
            $(
                $(#[$doc])*
                #[inline]
                pub fn $name(&self $(, $arg: $t)*) -> $ret {
                    match &self.imp {
                        Imp::V2(i) => i.$name($($arg),*),
                        Imp::V3(i) => i.$name($($arg),*),
                    }
                }
            )*
        }
    };
}

forward! {
    /// The instance name.
    fn name(&self) -> &str;
    /// The FMU.
    fn fmu(&self) -> &Arc<Fmu>;
    /// The interface it was instantiated for.
    fn interface(&self) -> Interface;
    /// The FMU's time as last set or stepped to by this wrapper.
    fn time(&self) -> f64;
    /// The messages logged so far (the last 200).
    fn log(&self) -> Vec<LogMessage>;
    /// Debug logging for all categories (`fmi2SetDebugLogging`, `fmi3SetDebugLogging`).
    fn set_debug_logging(&self, on: bool) -> Result<()>;
    /// The experiment (`fmi2SetupExperiment`; FMI 3.0: the arguments of the next
    /// `fmi3EnterInitializationMode`).
    fn setup_experiment(&self, tolerance: Option<f64>, start: f64, stop: Option<f64>) -> Result<()>;
    /// Enters Initialization Mode.
    fn enter_initialization_mode(&self) -> Result<()>;
    /// Exits Initialization Mode (FMI 3.0 Co-Simulation with Event Mode: and runs the initial
    /// event iteration).
    fn exit_initialization_mode(&self) -> Result<()>;
    /// Terminates (once).
    fn terminate(&self) -> Result<()>;
    /// Resets (`fmi2Reset` / `fmi3Reset`): the instance as just instantiated, its log and
    /// time included.
    fn reset(&self) -> Result<()>;
    /// Reads Real variables (FMI 3.0: floating-point elements).
    fn get_real(&self, vrs: &[u32], out: &mut [f64]) -> Result<()>;
    /// Writes Real variables.
    fn set_real(&self, vrs: &[u32], values: &[f64]) -> Result<()>;
    /// Reads Integer variables (FMI 3.0: any integer type, within `i32`).
    fn get_integer(&self, vrs: &[u32], out: &mut [i32]) -> Result<()>;
    /// Writes Integer variables.
    fn set_integer(&self, vrs: &[u32], values: &[i32]) -> Result<()>;
    /// Reads Boolean variables.
    fn get_boolean(&self, vrs: &[u32], out: &mut [bool]) -> Result<()>;
    /// Writes Boolean variables.
    fn set_boolean(&self, vrs: &[u32], values: &[bool]) -> Result<()>;
    /// Reads String variables (copied).
    fn get_string(&self, vrs: &[u32]) -> Result<Vec<String>>;
    /// Writes String variables.
    fn set_string(&self, vrs: &[u32], values: &[&str]) -> Result<()>;
    /// Whether the binary exports the FMU-state functions.
    fn has_state_functions(&self) -> bool;
    /// Gets the FMU state into a new state.
    fn get_state(&self) -> Result<FmuState>;
    /// Gets the FMU state into an existing state (the FMU reuses its memory).
    fn update_state(&self, state: &mut FmuState) -> Result<()>;
    /// Sets the FMU state.
    fn set_state(&self, state: &FmuState) -> Result<()>;
    /// Frees a state.
    fn free_state(&self, state: FmuState) -> Result<()>;
    /// Serializes a state.
    fn serialize_state(&self, state: &FmuState) -> Result<Vec<u8>>;
    /// Deserializes a state saved at `time`.
    fn deserialize_state(&self, bytes: &[u8], time: f64) -> Result<FmuState>;
    /// Directional derivative of `unknowns` with respect to `knowns`.
    fn directional_derivative(&self, unknowns: &[u32], knowns: &[u32], dv_known: &[f64], dv_unknown: &mut [f64]) -> Result<()>;
    /// A communication step from `t` by `h` (FMI 3.0: events inside it handled at their
    /// times). On success the time becomes `t + h`; a stop is an error for which
    /// [`Error::is_discard`] holds.
    fn do_step(&self, t: f64, h: f64, no_set_prior: bool) -> Result<()>;
    /// The time the last step reached (`fmi2LastSuccessfulTime`).
    fn last_successful_time(&self) -> Result<f64>;
    /// Whether the model stopped (`fmi2Terminated`, FMI 3.0 `terminateSimulation`).
    fn terminated_status(&self) -> Result<bool>;
    /// First-order input derivatives (FMI 2.0 only).
    fn set_real_input_derivatives(&self, vrs: &[u32], order: &[i32], values: &[f64]) -> Result<()>;
    /// Sets the time (ME).
    fn set_time(&self, t: f64) -> Result<()>;
    /// Sets the continuous states (ME).
    fn set_continuous_states(&self, x: &[f64]) -> Result<()>;
    /// Reads the continuous states (ME).
    fn get_continuous_states(&self, x: &mut [f64]) -> Result<()>;
    /// Reads the state derivatives (ME).
    fn get_derivatives(&self, dx: &mut [f64]) -> Result<()>;
    /// Reads the event indicators (ME).
    fn get_event_indicators(&self, z: &mut [f64]) -> Result<()>;
    /// Reads the nominal values of the continuous states (ME).
    fn get_nominals(&self, x: &mut [f64]) -> Result<()>;
    /// Enters Event Mode (ME).
    fn enter_event_mode(&self) -> Result<()>;
    /// One pass of the event iteration (`fmi2NewDiscreteStates`; FMI 3.0
    /// `fmi3UpdateDiscreteStates`, with the input clocks due activated first).
    fn new_discrete_states(&self) -> Result<fmi2EventInfo>;
    /// Enters Continuous-Time Mode (ME).
    fn enter_continuous_time_mode(&self) -> Result<()>;
    /// An integrator step was completed: `(enterEventMode, terminateSimulation)` (ME).
    fn completed_integrator_step(&self, no_set_prior: bool) -> Result<(bool, bool)>;
}

impl Instance2 {
    pub(crate) fn new(
        fmu: Arc<Fmu>,
        name: &str,
        interface: Interface,
        options: &InstanceOptions,
    ) -> Result<Self> {
        let lib = fmu.library(interface)?;
        let md = fmu.model_description();
        let label = format!("instance '{name}' of {}", fmu.path().display());
        let log = Box::new(LogState {
            messages: Mutex::new(VecDeque::new()),
            echo: options.echo_log,
            label: name.to_string(),
        });
        let env = Box::new(LogEnvironment {
            sink: log_sink,
            context: &*log as *const LogState as *mut c_void,
        });
        // SAFETY: the logger shim has exactly the variadic fmi2CallbackLogger signature; the
        // function pointer type differs only in how the export side spells it.
        let logger: unsafe extern "C" fn(
            fmi2ComponentEnvironment,
            fmi2String,
            c_int,
            fmi2String,
            fmi2String,
            ...
        ) = drake_fmu_logger;
        let callbacks = Box::new(fmi2CallbackFunctions {
            logger: Some(logger),
            allocateMemory: Some(fmu_calloc),
            freeMemory: Some(fmu_free),
            stepFinished: None,
            componentEnvironment: &*env as *const LogEnvironment as *mut c_void,
        });
        let bad = |what: &str| {
            Error::variable(
                fmu.path(),
                format!("instance '{name}'"),
                format!("{what} contains a NUL byte"),
            )
        };
        let cname = CString::new(name).map_err(|_| bad("the instance name"))?;
        let guid = CString::new(md.guid.as_str()).map_err(|_| bad("the GUID"))?;
        let uri = CString::new(fmu.resource_uri()).map_err(|_| bad("the resource path"))?;
        let kind: c_int = match interface {
            Interface::ModelExchange => 0,
            Interface::CoSimulation => 1,
        };
        guard::enter("fmi2Instantiate", &label);
        // SAFETY: fmi2Instantiate of the loaded library, with NUL-terminated strings and a
        // callbacks struct that outlives the instance (boxed in it).
        let c = unsafe {
            (lib.common.instantiate)(
                cname.as_ptr(),
                kind,
                guid.as_ptr(),
                uri.as_ptr(),
                &*callbacks,
                options.visible as fmi2Boolean,
                options.logging as fmi2Boolean,
            )
        };
        guard::leave();
        let log_lines = |log: &LogState| -> Vec<String> {
            log.messages
                .lock()
                .map(|q| q.iter().map(|m| m.message.clone()).collect())
                .unwrap_or_default()
        };
        if c.is_null() {
            return Err(Error::Call {
                path: fmu.path().into(),
                instance: name.into(),
                function: "fmi2Instantiate",
                status: "NULL (instantiation failed)",
                time: 0.0,
                log: log_lines(&log),
            });
        }
        Ok(Instance2 {
            c,
            lib,
            interface,
            name: name.to_string(),
            label,
            time: Cell::new(0.0),
            fatal: Cell::new(false),
            terminated: Cell::new(false),
            _callbacks: callbacks,
            _env: env,
            log,
            _strings: vec![cname, guid, uri],
            scratch_i: RefCell::new(Vec::new()),
            fmu,
        })
    }

    pub fn name(&self) -> &str {
        &self.name
    }

    /// The FMU.
    pub fn fmu(&self) -> &Arc<Fmu> {
        &self.fmu
    }

    /// The interface it was instantiated for.
    pub fn interface(&self) -> Interface {
        self.interface
    }

    /// The FMU's time as last set or stepped to by this wrapper.
    pub fn time(&self) -> f64 {
        self.time.get()
    }

    /// The messages logged so far (the last 200).
    pub fn log(&self) -> Vec<LogMessage> {
        self.log
            .messages
            .lock()
            .map(|q| q.iter().cloned().collect())
            .unwrap_or_default()
    }

    fn error(&self, function: &'static str, status: Status) -> Error {
        let log = self
            .log
            .messages
            .lock()
            .map(|q| {
                q.iter()
                    .rev()
                    .take(5)
                    .rev()
                    .map(|m| format!("{}: {}", m.category, m.message))
                    .collect()
            })
            .unwrap_or_default();
        Error::Call {
            path: self.fmu.path().into(),
            instance: self.name.clone(),
            function,
            status: ffi::status_name(status),
            time: self.time.get(),
            log,
        }
    }

    #[inline]
    fn check(&self, function: &'static str, status: Status) -> Result<()> {
        match status {
            ffi::OK | ffi::WARNING => Ok(()),
            s => {
                if s == ffi::FATAL || !(0..=5).contains(&s) {
                    self.fatal.set(true);
                }
                Err(self.error(function, s))
            }
        }
    }

    fn cs(&self) -> Result<&CoSimulationFunctions> {
        self.lib
            .cs
            .as_ref()
            .filter(|_| self.interface == Interface::CoSimulation)
            .ok_or_else(|| {
                Error::unsupported(
                    self.fmu.path(),
                    format!("instance '{}' is not a Co-Simulation instance", self.name),
                )
            })
    }

    fn me(&self) -> Result<&ModelExchangeFunctions> {
        self.lib
            .me
            .as_ref()
            .filter(|_| self.interface == Interface::ModelExchange)
            .ok_or_else(|| {
                Error::unsupported(
                    self.fmu.path(),
                    format!("instance '{}' is not a Model Exchange instance", self.name),
                )
            })
    }

    /// `fmi2SetDebugLogging` for all categories.
    pub fn set_debug_logging(&self, on: bool) -> Result<()> {
        call!(
            self,
            "fmi2SetDebugLogging",
            self.lib.common.set_debug_logging,
            (self.c, on as fmi2Boolean, 0, std::ptr::null())
        )
    }

    /// `fmi2SetupExperiment`.
    pub fn setup_experiment(
        &self,
        tolerance: Option<f64>,
        start: f64,
        stop: Option<f64>,
    ) -> Result<()> {
        self.time.set(start);
        call!(
            self,
            "fmi2SetupExperiment",
            self.lib.common.setup_experiment,
            (
                self.c,
                tolerance.is_some() as fmi2Boolean,
                tolerance.unwrap_or(0.0),
                start,
                stop.is_some() as fmi2Boolean,
                stop.unwrap_or(0.0)
            )
        )
    }

    /// `fmi2EnterInitializationMode`.
    pub fn enter_initialization_mode(&self) -> Result<()> {
        call!(
            self,
            "fmi2EnterInitializationMode",
            self.lib.common.enter_initialization_mode,
            (self.c)
        )
    }

    /// `fmi2ExitInitializationMode`.
    pub fn exit_initialization_mode(&self) -> Result<()> {
        call!(
            self,
            "fmi2ExitInitializationMode",
            self.lib.common.exit_initialization_mode,
            (self.c)
        )
    }

    /// `fmi2Terminate` (once).
    pub fn terminate(&self) -> Result<()> {
        if self.terminated.replace(true) {
            return Ok(());
        }
        call!(self, "fmi2Terminate", self.lib.common.terminate, (self.c))
    }

    /// `fmi2Reset`: the instance as just instantiated (its log and time too, so that a run
    /// after a reset gives the messages of a new instance's).
    pub fn reset(&self) -> Result<()> {
        self.terminated.set(false);
        self.time.set(0.0);
        self.log.clear();
        call!(self, "fmi2Reset", self.lib.common.reset, (self.c))
    }

    /// `fmi2GetReal` of `vrs` into `out` (same length).
    #[inline]
    pub fn get_real(&self, vrs: &[u32], out: &mut [f64]) -> Result<()> {
        assert_eq!(vrs.len(), out.len());
        if vrs.is_empty() {
            return Ok(());
        }
        call!(
            self,
            "fmi2GetReal",
            self.lib.common.get_real,
            (self.c, vrs.as_ptr(), vrs.len(), out.as_mut_ptr())
        )
    }

    /// `fmi2SetReal` of `vrs` to `values` (same length).
    #[inline]
    pub fn set_real(&self, vrs: &[u32], values: &[f64]) -> Result<()> {
        assert_eq!(vrs.len(), values.len());
        if vrs.is_empty() {
            return Ok(());
        }
        call!(
            self,
            "fmi2SetReal",
            self.lib.common.set_real,
            (self.c, vrs.as_ptr(), vrs.len(), values.as_ptr())
        )
    }

    /// `fmi2GetInteger`.
    pub fn get_integer(&self, vrs: &[u32], out: &mut [i32]) -> Result<()> {
        assert_eq!(vrs.len(), out.len());
        if vrs.is_empty() {
            return Ok(());
        }
        call!(
            self,
            "fmi2GetInteger",
            self.lib.common.get_integer,
            (self.c, vrs.as_ptr(), vrs.len(), out.as_mut_ptr())
        )
    }

    /// `fmi2SetInteger`.
    pub fn set_integer(&self, vrs: &[u32], values: &[i32]) -> Result<()> {
        assert_eq!(vrs.len(), values.len());
        if vrs.is_empty() {
            return Ok(());
        }
        call!(
            self,
            "fmi2SetInteger",
            self.lib.common.set_integer,
            (self.c, vrs.as_ptr(), vrs.len(), values.as_ptr())
        )
    }

    /// `fmi2GetBoolean`.
    pub fn get_boolean(&self, vrs: &[u32], out: &mut [bool]) -> Result<()> {
        assert_eq!(vrs.len(), out.len());
        if vrs.is_empty() {
            return Ok(());
        }
        let mut tmp = self.scratch_i.borrow_mut();
        tmp.clear();
        tmp.resize(vrs.len(), 0);
        call!(
            self,
            "fmi2GetBoolean",
            self.lib.common.get_boolean,
            (self.c, vrs.as_ptr(), vrs.len(), tmp.as_mut_ptr())
        )?;
        for (o, v) in out.iter_mut().zip(tmp.iter()) {
            *o = *v != 0;
        }
        Ok(())
    }

    /// `fmi2SetBoolean`.
    pub fn set_boolean(&self, vrs: &[u32], values: &[bool]) -> Result<()> {
        assert_eq!(vrs.len(), values.len());
        if vrs.is_empty() {
            return Ok(());
        }
        let tmp: Vec<fmi2Boolean> = values.iter().map(|&b| b as fmi2Boolean).collect();
        call!(
            self,
            "fmi2SetBoolean",
            self.lib.common.set_boolean,
            (self.c, vrs.as_ptr(), vrs.len(), tmp.as_ptr())
        )
    }

    /// `fmi2GetString` (copied into owned strings).
    pub fn get_string(&self, vrs: &[u32]) -> Result<Vec<String>> {
        let mut ptrs: Vec<fmi2String> = vec![std::ptr::null(); vrs.len()];
        if !vrs.is_empty() {
            call!(
                self,
                "fmi2GetString",
                self.lib.common.get_string,
                (self.c, vrs.as_ptr(), vrs.len(), ptrs.as_mut_ptr())
            )?;
        }
        Ok(ptrs
            .iter()
            .map(|&p| {
                if p.is_null() {
                    String::new()
                } else {
                    // SAFETY: the FMU returns NUL-terminated strings valid until its next call.
                    unsafe { CStr::from_ptr(p) }.to_string_lossy().into_owned()
                }
            })
            .collect())
    }

    /// `fmi2SetString`.
    pub fn set_string(&self, vrs: &[u32], values: &[&str]) -> Result<()> {
        assert_eq!(vrs.len(), values.len());
        if vrs.is_empty() {
            return Ok(());
        }
        let owned: Vec<CString> = values
            .iter()
            .map(|s| CString::new(*s).unwrap_or_default())
            .collect();
        let ptrs: Vec<fmi2String> = owned.iter().map(|s| s.as_ptr()).collect();
        call!(
            self,
            "fmi2SetString",
            self.lib.common.set_string,
            (self.c, vrs.as_ptr(), vrs.len(), ptrs.as_ptr())
        )
    }

    /// Whether the binary exports the FMU-state functions.
    pub fn has_state_functions(&self) -> bool {
        self.lib.has_state_functions
    }

    /// `fmi2GetFMUstate` into a new state.
    pub fn get_state(&self) -> Result<FmuState> {
        let mut p: fmi2FMUstate = std::ptr::null_mut();
        call!(
            self,
            "fmi2GetFMUstate",
            self.lib.common.get_fmu_state,
            (self.c, &mut p)
        )?;
        Ok(FmuState {
            ptr: p,
            time: self.time.get(),
        })
    }

    /// `fmi2GetFMUstate` into an existing state (the FMU reuses its memory).
    pub fn update_state(&self, state: &mut FmuState) -> Result<()> {
        call!(
            self,
            "fmi2GetFMUstate",
            self.lib.common.get_fmu_state,
            (self.c, &mut state.ptr)
        )?;
        state.time = self.time.get();
        Ok(())
    }

    /// `fmi2SetFMUstate`.
    pub fn set_state(&self, state: &FmuState) -> Result<()> {
        call!(
            self,
            "fmi2SetFMUstate",
            self.lib.common.set_fmu_state,
            (self.c, state.ptr)
        )?;
        self.time.set(state.time);
        Ok(())
    }

    /// `fmi2FreeFMUstate`.
    pub fn free_state(&self, mut state: FmuState) -> Result<()> {
        call!(
            self,
            "fmi2FreeFMUstate",
            self.lib.common.free_fmu_state,
            (self.c, &mut state.ptr)
        )
    }

    /// `fmi2SerializedFMUstateSize` + `fmi2SerializeFMUstate`.
    pub fn serialize_state(&self, state: &FmuState) -> Result<Vec<u8>> {
        let mut n = 0usize;
        call!(
            self,
            "fmi2SerializedFMUstateSize",
            self.lib.common.serialized_fmu_state_size,
            (self.c, state.ptr, &mut n)
        )?;
        let mut bytes = vec![0u8; n];
        call!(
            self,
            "fmi2SerializeFMUstate",
            self.lib.common.serialize_fmu_state,
            (self.c, state.ptr, bytes.as_mut_ptr().cast(), n)
        )?;
        Ok(bytes)
    }

    /// `fmi2DeSerializeFMUstate`.
    pub fn deserialize_state(&self, bytes: &[u8], time: f64) -> Result<FmuState> {
        let mut p: fmi2FMUstate = std::ptr::null_mut();
        call!(
            self,
            "fmi2DeSerializeFMUstate",
            self.lib.common.deserialize_fmu_state,
            (self.c, bytes.as_ptr().cast(), bytes.len(), &mut p)
        )?;
        Ok(FmuState { ptr: p, time })
    }

    /// `fmi2GetDirectionalDerivative`.
    pub fn directional_derivative(
        &self,
        unknowns: &[u32],
        knowns: &[u32],
        dv_known: &[f64],
        dv_unknown: &mut [f64],
    ) -> Result<()> {
        assert_eq!(knowns.len(), dv_known.len());
        assert_eq!(unknowns.len(), dv_unknown.len());
        call!(
            self,
            "fmi2GetDirectionalDerivative",
            self.lib.common.get_directional_derivative,
            (
                self.c,
                unknowns.as_ptr(),
                unknowns.len(),
                knowns.as_ptr(),
                knowns.len(),
                dv_known.as_ptr(),
                dv_unknown.as_mut_ptr()
            )
        )
    }

    // ---- Co-Simulation ----

    /// `fmi2DoStep(t, h)`. On success the instance's time becomes `t + h`. `fmi2Discard` is
    /// returned as an error for which [`Error::is_discard`] holds.
    #[inline]
    pub fn do_step(&self, t: f64, h: f64, no_set_prior: bool) -> Result<()> {
        let cs = self.cs()?;
        self.time.set(t);
        call!(
            self,
            "fmi2DoStep",
            cs.do_step,
            (self.c, t, h, no_set_prior as fmi2Boolean)
        )?;
        self.time.set(t + h);
        Ok(())
    }

    /// `fmi2GetRealStatus(fmi2LastSuccessfulTime)`.
    pub fn last_successful_time(&self) -> Result<f64> {
        let cs = self.cs()?;
        let mut v = 0.0;
        call!(
            self,
            "fmi2GetRealStatus",
            cs.get_real_status,
            (self.c, fmi2LastSuccessfulTime, &mut v)
        )?;
        Ok(v)
    }

    /// `fmi2GetBooleanStatus(fmi2Terminated)`.
    pub fn terminated_status(&self) -> Result<bool> {
        let cs = self.cs()?;
        let mut v: fmi2Boolean = 0;
        call!(
            self,
            "fmi2GetBooleanStatus",
            cs.get_boolean_status,
            (self.c, fmi2Terminated, &mut v)
        )?;
        Ok(v != 0)
    }

    /// `fmi2SetRealInputDerivatives` (first order).
    pub fn set_real_input_derivatives(
        &self,
        vrs: &[u32],
        order: &[i32],
        values: &[f64],
    ) -> Result<()> {
        let cs = self.cs()?;
        call!(
            self,
            "fmi2SetRealInputDerivatives",
            cs.set_real_input_derivatives,
            (
                self.c,
                vrs.as_ptr(),
                vrs.len(),
                order.as_ptr(),
                values.as_ptr()
            )
        )
    }

    // ---- Model Exchange ----

    /// `fmi2SetTime`.
    #[inline]
    pub fn set_time(&self, t: f64) -> Result<()> {
        let me = self.me()?;
        self.time.set(t);
        call!(self, "fmi2SetTime", me.set_time, (self.c, t))
    }

    /// `fmi2SetContinuousStates`.
    #[inline]
    pub fn set_continuous_states(&self, x: &[f64]) -> Result<()> {
        let me = self.me()?;
        call!(
            self,
            "fmi2SetContinuousStates",
            me.set_continuous_states,
            (self.c, x.as_ptr(), x.len())
        )
    }

    /// `fmi2GetContinuousStates`.
    pub fn get_continuous_states(&self, x: &mut [f64]) -> Result<()> {
        let me = self.me()?;
        call!(
            self,
            "fmi2GetContinuousStates",
            me.get_continuous_states,
            (self.c, x.as_mut_ptr(), x.len())
        )
    }

    /// `fmi2GetDerivatives`.
    #[inline]
    pub fn get_derivatives(&self, dx: &mut [f64]) -> Result<()> {
        let me = self.me()?;
        call!(
            self,
            "fmi2GetDerivatives",
            me.get_derivatives,
            (self.c, dx.as_mut_ptr(), dx.len())
        )
    }

    /// `fmi2GetEventIndicators`.
    #[inline]
    pub fn get_event_indicators(&self, z: &mut [f64]) -> Result<()> {
        let me = self.me()?;
        call!(
            self,
            "fmi2GetEventIndicators",
            me.get_event_indicators,
            (self.c, z.as_mut_ptr(), z.len())
        )
    }

    /// `fmi2GetNominalsOfContinuousStates`.
    pub fn get_nominals(&self, x: &mut [f64]) -> Result<()> {
        let me = self.me()?;
        call!(
            self,
            "fmi2GetNominalsOfContinuousStates",
            me.get_nominals_of_continuous_states,
            (self.c, x.as_mut_ptr(), x.len())
        )
    }

    /// `fmi2EnterEventMode`.
    pub fn enter_event_mode(&self) -> Result<()> {
        let me = self.me()?;
        call!(self, "fmi2EnterEventMode", me.enter_event_mode, (self.c))
    }

    /// `fmi2NewDiscreteStates`.
    pub fn new_discrete_states(&self) -> Result<fmi2EventInfo> {
        let me = self.me()?;
        let mut info = fmi2EventInfo::default();
        call!(
            self,
            "fmi2NewDiscreteStates",
            me.new_discrete_states,
            (self.c, &mut info)
        )?;
        Ok(info)
    }

    /// `fmi2EnterContinuousTimeMode`.
    pub fn enter_continuous_time_mode(&self) -> Result<()> {
        let me = self.me()?;
        call!(
            self,
            "fmi2EnterContinuousTimeMode",
            me.enter_continuous_time_mode,
            (self.c)
        )
    }

    /// `fmi2CompletedIntegratorStep`; returns `(enterEventMode, terminateSimulation)`.
    pub fn completed_integrator_step(&self, no_set_prior: bool) -> Result<(bool, bool)> {
        let me = self.me()?;
        let (mut e, mut t): (fmi2Boolean, fmi2Boolean) = (0, 0);
        call!(
            self,
            "fmi2CompletedIntegratorStep",
            me.completed_integrator_step,
            (self.c, no_set_prior as fmi2Boolean, &mut e, &mut t)
        )?;
        Ok((e != 0, t != 0))
    }
}

impl Drop for Instance2 {
    fn drop(&mut self) {
        if self.fatal.get() {
            // The standard forbids any further call after fmi2Fatal; the instance leaks.
            return;
        }
        guard::enter("fmi2FreeInstance", &self.label);
        // SAFETY: the live instance from fmi2Instantiate of this library, freed once.
        unsafe { (self.lib.common.free_instance)(self.c) };
        guard::leave();
    }
}
