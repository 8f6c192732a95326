//! One instance of an imported FMI 3.0 FMU: the safe wrapper over the fmi3 C functions,
//! with the API of the FMI 2.0 wrapper (so that [`FmuSystem`](crate::import::FmuSystem), the
//! master and the SSP runner use either version the same way).
//!
//! What FMI 3.0 adds is handled here:
//! - values by view row ([`View3`]): each row is an element of an FMI 3.0 variable of some
//!   type; scalars of one type go in one call, array elements read or write the whole array;
//! - Co-Simulation with Event Mode and early return (when the FMU declares `hasEventMode`):
//!   `do_step(t, h)` runs `fmi3DoStep` to `t + h`, and where the FMU returns early at an
//!   event (`eventHandlingNeeded`), at its `nextEventTime` or at a clock tick, handles the
//!   event at that exact time (Event Mode, the periodic input clocks due then activated,
//!   `fmi3UpdateDiscreteStates` until done, Step Mode) and goes on;
//! - Model Exchange: `fmi3UpdateDiscreteStates` as the event iteration, with the input clocks
//!   due at the event time activated first, and the next clock tick merged into
//!   `nextEventTime`;
//! - the FMI 3.0 logger (not variadic: no C shim).

use std::cell::{Cell, RefCell};
use std::ffi::{CStr, CString};
use std::os::raw::{c_char, c_int, c_void};
use std::sync::Arc;

use drake_fmi::fmi2::fmi2EventInfo;
use drake_fmi::fmi3::{self as ffi3, *};

use super::library::FmuLibrary3;
use super::view::{Element, Type3, View3};
use crate::import::error::{Error, Result};
use crate::import::fmu::{Fmu, Interface};
use crate::import::guard;
use crate::import::instance::{FmuState, InstanceOptions, LogMessage, LogState};
use drake_xml::fmi3::IntType;

/// The status name of a `terminateSimulation` from `fmi3DoStep`: an [`Error::Call`] with it
/// is a discard ([`Error::is_discard`]); the time reached is `last_successful_time`.
pub(crate) const TERMINATED: &str = "fmi3OK with terminateSimulation = true";

unsafe extern "C" fn log_message(
    env: fmi3InstanceEnvironment,
    status: c_int,
    category: fmi3String,
    message: fmi3String,
) {
    let _ = std::panic::catch_unwind(|| {
        if env.is_null() {
            return;
        }
        let text = |p: *const c_char| {
            if p.is_null() {
                String::new()
            } else {
                // SAFETY: the FMU passes NUL-terminated strings valid during the call.
                unsafe { CStr::from_ptr(p) }.to_string_lossy().into_owned()
            }
        };
        // SAFETY: `env` is the `LogState` boxed in the instance, which outlives every call
        // into the FMU.
        let state = unsafe { &*(env as *const LogState) };
        state.push(
            LogMessage {
                status,
                category: text(category),
                message: text(message),
            },
            ffi3::status_name(status),
        );
    });
}

// SAFETY: as for the FMI 2.0 instance: the raw pointer is the FMU's instance, owned here;
// FMI 3.0 allows calling it from any thread as long as calls do not overlap (the wrapper is
// not `Sync`); the other fields are `Send`.
unsafe impl Send for Instance3 {}

/// An instance of an FMI 3.0 FMU. See the [module docs](self).
pub(crate) struct Instance3 {
    c: fmi3Instance,
    lib: Arc<FmuLibrary3>,
    view: Arc<View3>,
    fmu: Arc<Fmu>,
    interface: Interface,
    name: String,
    label: String,
    time: Cell<f64>,
    start_time: Cell<f64>,
    experiment: Cell<(Option<f64>, Option<f64>)>,
    fatal: Cell<bool>,
    terminated: Cell<bool>,
    /// Co-Simulation: the FMU runs with Event Mode and early return.
    event_mode: bool,
    /// The next time event the FMU announced (`nextEventTime`).
    next_event: Cell<Option<f64>>,
    /// The model stopped (`terminateSimulation`), at this time.
    stopped_at: Cell<Option<f64>>,
    /// The time the clocks were last activated at (once per event time).
    clocks_done_at: Cell<f64>,
    log: Box<LogState>,
    _strings: Vec<CString>,
    vr_buf: RefCell<Vec<u32>>,
    f64_buf: RefCell<Vec<f64>>,
}

/// The status check of every call.
macro_rules! call {
    ($self:ident, $name:literal, $f:expr, ($($arg:expr),*)) => {{
        if $self.fatal.get() {
            return Err($self.error($name, ffi3::status_name(FATAL)));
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

impl Instance3 {
    pub(crate) fn new(
        fmu: Arc<Fmu>,
        view: Arc<View3>,
        name: &str,
        interface: Interface,
        options: &InstanceOptions,
    ) -> Result<Self> {
        let lib = fmu.library3(interface)?;
        let label = format!("instance '{name}' of {}", fmu.path().display());
        let log = Box::new(LogState::new(name, options.echo_log));
        let env = &*log as *const LogState as *mut c_void;
        let bad = |what: &str| {
            Error::variable(
                fmu.path(),
                format!("instance '{name}'"),
                format!("{what} contains a NUL byte"),
            )
        };
        let cname = CString::new(name).map_err(|_| bad("the instance name"))?;
        let token =
            CString::new(view.md3.instantiation_token.as_str()).map_err(|_| bad("the token"))?;
        let resources = fmu.directory().join("resources");
        let res = CString::new(format!("{}/", resources.display()))
            .map_err(|_| bad("the resource path"))?;
        let event_mode = view
            .md3
            .co_simulation
            .as_ref()
            .is_some_and(|cs| cs.has_event_mode);
        guard::enter("fmi3Instantiate", &label);
        let c = match interface {
            Interface::ModelExchange => {
                let f = lib.instantiate_me.ok_or_else(|| {
                    Error::unsupported(fmu.path(), "the binary has no fmi3InstantiateModelExchange")
                })?;
                // SAFETY: fmi3InstantiateModelExchange of the loaded library, with
                // NUL-terminated strings and an environment (the boxed log) that outlives the
                // instance.
                unsafe {
                    f(
                        cname.as_ptr(),
                        token.as_ptr(),
                        res.as_ptr(),
                        u8::from(options.visible),
                        u8::from(options.logging),
                        env,
                        Some(log_message),
                    )
                }
            }
            Interface::CoSimulation => {
                let f = lib.instantiate_cs.ok_or_else(|| {
                    Error::unsupported(fmu.path(), "the binary has no fmi3InstantiateCoSimulation")
                })?;
                // SAFETY: as above; no intermediate variables and no callback.
                unsafe {
                    f(
                        cname.as_ptr(),
                        token.as_ptr(),
                        res.as_ptr(),
                        u8::from(options.visible),
                        u8::from(options.logging),
                        u8::from(event_mode),
                        u8::from(event_mode),
                        std::ptr::null(),
                        0,
                        env,
                        Some(log_message),
                        None,
                    )
                }
            }
        };
        guard::leave();
        if c.is_null() {
            return Err(Error::Call {
                path: fmu.path().into(),
                instance: name.into(),
                function: "fmi3Instantiate",
                status: "NULL (instantiation failed)",
                time: 0.0,
                log: log.lines(),
            });
        }
        Ok(Instance3 {
            c,
            lib,
            view,
            interface,
            name: name.to_string(),
            label,
            time: Cell::new(0.0),
            start_time: Cell::new(0.0),
            experiment: Cell::new((None, None)),
            fatal: Cell::new(false),
            terminated: Cell::new(false),
            event_mode: event_mode && interface == Interface::CoSimulation,
            next_event: Cell::new(None),
            stopped_at: Cell::new(None),
            clocks_done_at: Cell::new(f64::NAN),
            log,
            _strings: vec![cname, token, res],
            vr_buf: RefCell::new(Vec::new()),
            f64_buf: RefCell::new(Vec::new()),
            fmu,
        })
    }

    pub fn name(&self) -> &str {
        &self.name
    }

    pub fn fmu(&self) -> &Arc<Fmu> {
        &self.fmu
    }

    pub fn interface(&self) -> Interface {
        self.interface
    }

    pub fn time(&self) -> f64 {
        self.time.get()
    }

    pub fn log(&self) -> Vec<LogMessage> {
        self.log.messages()
    }

    fn error(&self, function: &'static str, status: &'static str) -> Error {
        Error::Call {
            path: self.fmu.path().into(),
            instance: self.name.clone(),
            function,
            status,
            time: self.time.get(),
            log: self.log.last_lines(5),
        }
    }

    #[inline]
    fn check(&self, function: &'static str, status: ffi3::Status) -> Result<()> {
        match status {
            OK | WARNING => Ok(()),
            s => {
                if s == FATAL || !(0..=4).contains(&s) {
                    self.fatal.set(true);
                }
                Err(self.error(function, ffi3::status_name(s)))
            }
        }
    }

    fn unsupported(&self, what: &str) -> Error {
        Error::unsupported(self.fmu.path(), format!("instance '{}': {what}", self.name))
    }

    pub fn set_debug_logging(&self, on: bool) -> Result<()> {
        call!(
            self,
            "fmi3SetDebugLogging",
            self.lib.set_debug_logging,
            (self.c, u8::from(on), 0, std::ptr::null())
        )
    }

    /// FMI 3.0 has no separate experiment call: remembered for `fmi3EnterInitializationMode`.
    pub fn setup_experiment(
        &self,
        tolerance: Option<f64>,
        start: f64,
        stop: Option<f64>,
    ) -> Result<()> {
        self.time.set(start);
        self.start_time.set(start);
        self.experiment.set((tolerance, stop));
        Ok(())
    }

    pub fn enter_initialization_mode(&self) -> Result<()> {
        let (tol, stop) = self.experiment.get();
        call!(
            self,
            "fmi3EnterInitializationMode",
            self.lib.enter_initialization_mode,
            (
                self.c,
                u8::from(tol.is_some()),
                tol.unwrap_or(0.0),
                self.start_time.get(),
                u8::from(stop.is_some()),
                stop.unwrap_or(0.0)
            )
        )
    }

    /// `fmi3ExitInitializationMode`; Co-Simulation with Event Mode then runs the initial
    /// event iteration and enters Step Mode (Model Exchange leaves it to the caller, as in
    /// FMI 2.0).
    pub fn exit_initialization_mode(&self) -> Result<()> {
        call!(
            self,
            "fmi3ExitInitializationMode",
            self.lib.exit_initialization_mode,
            (self.c)
        )?;
        if self.event_mode {
            self.event_iteration()?;
            self.enter_step_mode()?;
        }
        Ok(())
    }

    pub fn terminate(&self) -> Result<()> {
        if self.terminated.replace(true) {
            return Ok(());
        }
        call!(self, "fmi3Terminate", self.lib.terminate, (self.c))
    }

    /// `fmi3Reset`: the instance as just instantiated (its log and times too).
    pub fn reset(&self) -> Result<()> {
        self.terminated.set(false);
        self.time.set(0.0);
        self.start_time.set(0.0);
        self.experiment.set((None, None));
        self.log.clear();
        self.stopped_at.set(None);
        self.next_event.set(None);
        self.clocks_done_at.set(f64::NAN);
        call!(self, "fmi3Reset", self.lib.reset, (self.c))
    }

    // ---- values ----

    fn element(&self, vr: u32) -> Result<Element> {
        self.view.element(vr).copied().ok_or_else(|| {
            Error::variable(
                self.fmu.path(),
                format!("instance '{}'", self.name),
                format!("value reference {vr} is not a variable of the FMU"),
            )
        })
    }

    /// Reads the elements `vrs` as f64 (integers and Booleans converted) into `out(j, v)`.
    fn get_numbers(&self, vrs: &[u32], mut out: impl FnMut(usize, f64)) -> Result<()> {
        for (j, &vr) in vrs.iter().enumerate() {
            let e = self.element(vr)?;
            let mut buf = self.f64_buf.borrow_mut();
            buf.clear();
            buf.resize(e.size, 0.0);
            self.get_variable(e, &mut buf)?;
            out(j, buf[e.index]);
        }
        Ok(())
    }

    /// Reads the whole variable of `e` as f64 into `buf` (`e.size` values).
    fn get_variable(&self, e: Element, buf: &mut [f64]) -> Result<()> {
        let vr = [e.vr];
        let n = e.size;
        macro_rules! typed {
            ($name:literal, $f:ident, $t:ty) => {{
                let mut v: Vec<$t> = vec![Default::default(); n];
                call!(
                    self,
                    $name,
                    self.lib.$f,
                    (self.c, vr.as_ptr(), 1, v.as_mut_ptr(), n)
                )?;
                for (o, x) in buf.iter_mut().zip(&v) {
                    *o = *x as f64;
                }
            }};
        }
        match e.ty {
            Type3::Float64 => call!(
                self,
                "fmi3GetFloat64",
                self.lib.get_float64,
                (self.c, vr.as_ptr(), 1, buf.as_mut_ptr(), n)
            )?,
            Type3::Float32 => typed!("fmi3GetFloat32", get_float32, f32),
            Type3::Int(IntType::Int8) => typed!("fmi3GetInt8", get_int8, i8),
            Type3::Int(IntType::UInt8) => typed!("fmi3GetUInt8", get_uint8, u8),
            Type3::Int(IntType::Int16) => typed!("fmi3GetInt16", get_int16, i16),
            Type3::Int(IntType::UInt16) => typed!("fmi3GetUInt16", get_uint16, u16),
            Type3::Int(IntType::Int32) => typed!("fmi3GetInt32", get_int32, i32),
            Type3::Int(IntType::UInt32) => typed!("fmi3GetUInt32", get_uint32, u32),
            Type3::Int(IntType::Int64) | Type3::Enumeration => {
                typed!("fmi3GetInt64", get_int64, i64)
            }
            Type3::Int(IntType::UInt64) => typed!("fmi3GetUInt64", get_uint64, u64),
            Type3::Boolean => {
                let mut v = vec![0u8; n];
                call!(
                    self,
                    "fmi3GetBoolean",
                    self.lib.get_boolean,
                    (self.c, vr.as_ptr(), 1, v.as_mut_ptr(), n)
                )?;
                for (o, x) in buf.iter_mut().zip(&v) {
                    *o = f64::from(u8::from(*x != 0));
                }
            }
            Type3::String => return Err(self.unsupported("a String variable is not a number")),
        }
        Ok(())
    }

    /// Writes the whole variable of `e` from f64 values (checked to fit the type).
    fn set_variable(&self, e: Element, values: &[f64]) -> Result<()> {
        let vr = [e.vr];
        let n = e.size;
        let range = |lo: f64, hi: f64| -> Result<()> {
            match values
                .iter()
                .find(|&&x| !(x >= lo && x <= hi && x.fract() == 0.0))
            {
                Some(x) => Err(Error::variable(
                    self.fmu.path(),
                    format!("instance '{}', value reference {}", self.name, e.vr),
                    format!("{x} is not a value of {:?}", e.ty),
                )),
                None => Ok(()),
            }
        };
        macro_rules! typed {
            ($name:literal, $f:ident, $t:ty) => {{
                range(<$t>::MIN as f64, <$t>::MAX as f64)?;
                let v: Vec<$t> = values.iter().map(|&x| x as $t).collect();
                call!(
                    self,
                    $name,
                    self.lib.$f,
                    (self.c, vr.as_ptr(), 1, v.as_ptr(), n)
                )?
            }};
        }
        match e.ty {
            Type3::Float64 => call!(
                self,
                "fmi3SetFloat64",
                self.lib.set_float64,
                (self.c, vr.as_ptr(), 1, values.as_ptr(), n)
            )?,
            Type3::Float32 => {
                let v: Vec<f32> = values.iter().map(|&x| x as f32).collect();
                call!(
                    self,
                    "fmi3SetFloat32",
                    self.lib.set_float32,
                    (self.c, vr.as_ptr(), 1, v.as_ptr(), n)
                )?
            }
            Type3::Int(IntType::Int8) => typed!("fmi3SetInt8", set_int8, i8),
            Type3::Int(IntType::UInt8) => typed!("fmi3SetUInt8", set_uint8, u8),
            Type3::Int(IntType::Int16) => typed!("fmi3SetInt16", set_int16, i16),
            Type3::Int(IntType::UInt16) => typed!("fmi3SetUInt16", set_uint16, u16),
            Type3::Int(IntType::Int32) => typed!("fmi3SetInt32", set_int32, i32),
            Type3::Int(IntType::UInt32) => typed!("fmi3SetUInt32", set_uint32, u32),
            Type3::Int(IntType::Int64) | Type3::Enumeration => {
                typed!("fmi3SetInt64", set_int64, i64)
            }
            Type3::Int(IntType::UInt64) => typed!("fmi3SetUInt64", set_uint64, u64),
            Type3::Boolean => {
                let v: Vec<u8> = values.iter().map(|&x| u8::from(x != 0.0)).collect();
                call!(
                    self,
                    "fmi3SetBoolean",
                    self.lib.set_boolean,
                    (self.c, vr.as_ptr(), 1, v.as_ptr(), n)
                )?
            }
            Type3::String => return Err(self.unsupported("a String variable is not a number")),
        }
        Ok(())
    }

    /// Writes elements `vrs` from `value(j)`: scalars directly, array elements by reading,
    /// changing and writing the array.
    fn set_numbers(&self, vrs: &[u32], value: impl Fn(usize) -> f64) -> Result<()> {
        for (j, &vr) in vrs.iter().enumerate() {
            let e = self.element(vr)?;
            let mut buf = self.f64_buf.borrow_mut();
            buf.clear();
            buf.resize(e.size, 0.0);
            if e.size > 1 {
                self.get_variable(e, &mut buf)?;
            }
            buf[e.index] = value(j);
            self.set_variable(e, &buf)?;
        }
        Ok(())
    }

    /// The Float64 scalars of `vrs` in one call (the common case), else element by element.
    #[inline]
    pub fn get_real(&self, vrs: &[u32], out: &mut [f64]) -> Result<()> {
        assert_eq!(vrs.len(), out.len());
        if vrs.is_empty() {
            return Ok(());
        }
        if let Some(v3) = self.scalars_of(vrs, Type3::Float64) {
            let v3 = v3.borrow();
            return call!(
                self,
                "fmi3GetFloat64",
                self.lib.get_float64,
                (self.c, v3.as_ptr(), v3.len(), out.as_mut_ptr(), out.len())
            );
        }
        self.get_numbers(vrs, |j, v| out[j] = v)
    }

    #[inline]
    pub fn set_real(&self, vrs: &[u32], values: &[f64]) -> Result<()> {
        assert_eq!(vrs.len(), values.len());
        if vrs.is_empty() {
            return Ok(());
        }
        if let Some(v3) = self.scalars_of(vrs, Type3::Float64) {
            let v3 = v3.borrow();
            return call!(
                self,
                "fmi3SetFloat64",
                self.lib.set_float64,
                (self.c, v3.as_ptr(), v3.len(), values.as_ptr(), values.len())
            );
        }
        self.set_numbers(vrs, |j| values[j])
    }

    /// The FMI 3.0 value references of `vrs` when all are scalars of type `ty`.
    fn scalars_of(&self, vrs: &[u32], ty: Type3) -> Option<&RefCell<Vec<u32>>> {
        let mut buf = self.vr_buf.borrow_mut();
        buf.clear();
        for &vr in vrs {
            let e = self.view.element(vr)?;
            if e.ty != ty || e.size != 1 {
                return None;
            }
            buf.push(e.vr);
        }
        Some(&self.vr_buf)
    }

    pub fn get_integer(&self, vrs: &[u32], out: &mut [i32]) -> Result<()> {
        assert_eq!(vrs.len(), out.len());
        let mut bad = None;
        self.get_numbers(vrs, |j, v| {
            if v.abs() > i32::MAX as f64 {
                bad = Some(v);
            }
            out[j] = v as i32;
        })?;
        match bad {
            Some(v) => Err(self.unsupported(&format!(
                "the integer value {v} does not fit the importer's 32-bit integers"
            ))),
            None => Ok(()),
        }
    }

    pub fn set_integer(&self, vrs: &[u32], values: &[i32]) -> Result<()> {
        assert_eq!(vrs.len(), values.len());
        self.set_numbers(vrs, |j| f64::from(values[j]))
    }

    pub fn get_boolean(&self, vrs: &[u32], out: &mut [bool]) -> Result<()> {
        assert_eq!(vrs.len(), out.len());
        self.get_numbers(vrs, |j, v| out[j] = v != 0.0)
    }

    pub fn set_boolean(&self, vrs: &[u32], values: &[bool]) -> Result<()> {
        assert_eq!(vrs.len(), values.len());
        self.set_numbers(vrs, |j| f64::from(u8::from(values[j])))
    }

    pub fn get_string(&self, vrs: &[u32]) -> Result<Vec<String>> {
        let mut out = Vec::with_capacity(vrs.len());
        for &vr in vrs {
            let e = self.element(vr)?;
            if e.ty != Type3::String {
                return Err(self.unsupported(&format!("value reference {vr} is not a String")));
            }
            let mut p: Vec<fmi3String> = vec![std::ptr::null(); e.size];
            call!(
                self,
                "fmi3GetString",
                self.lib.get_string,
                (self.c, [e.vr].as_ptr(), 1, p.as_mut_ptr(), e.size)
            )?;
            let s = p[e.index];
            out.push(if s.is_null() {
                String::new()
            } else {
                // SAFETY: the FMU returns NUL-terminated strings valid until its next call.
                unsafe { CStr::from_ptr(s) }.to_string_lossy().into_owned()
            });
        }
        Ok(out)
    }

    pub fn set_string(&self, vrs: &[u32], values: &[&str]) -> Result<()> {
        assert_eq!(vrs.len(), values.len());
        for (&vr, s) in vrs.iter().zip(values) {
            let e = self.element(vr)?;
            if e.ty != Type3::String || e.size != 1 {
                return Err(
                    self.unsupported(&format!("value reference {vr} is not a scalar String"))
                );
            }
            let owned = CString::new(*s).unwrap_or_default();
            call!(
                self,
                "fmi3SetString",
                self.lib.set_string,
                (self.c, [e.vr].as_ptr(), 1, [owned.as_ptr()].as_ptr(), 1)
            )?;
        }
        Ok(())
    }

    // ---- FMU state ----

    pub fn has_state_functions(&self) -> bool {
        self.lib.has_state_functions()
    }

    fn state_fn<T>(&self, f: Option<T>, name: &str) -> Result<T> {
        f.ok_or_else(|| self.unsupported(&format!("the binary has no {name}")))
    }

    pub fn get_state(&self) -> Result<FmuState> {
        let f = self.state_fn(self.lib.get_fmu_state, "fmi3GetFMUState")?;
        let mut p: fmi3FMUState = std::ptr::null_mut();
        call!(self, "fmi3GetFMUState", f, (self.c, &mut p))?;
        Ok(FmuState {
            ptr: p,
            time: self.time.get(),
        })
    }

    pub fn update_state(&self, state: &mut FmuState) -> Result<()> {
        let f = self.state_fn(self.lib.get_fmu_state, "fmi3GetFMUState")?;
        call!(self, "fmi3GetFMUState", f, (self.c, &mut state.ptr))?;
        state.time = self.time.get();
        Ok(())
    }

    pub fn set_state(&self, state: &FmuState) -> Result<()> {
        let f = self.state_fn(self.lib.set_fmu_state, "fmi3SetFMUState")?;
        call!(self, "fmi3SetFMUState", f, (self.c, state.ptr))?;
        self.time.set(state.time);
        self.stopped_at.set(None);
        Ok(())
    }

    pub fn free_state(&self, mut state: FmuState) -> Result<()> {
        let f = self.state_fn(self.lib.free_fmu_state, "fmi3FreeFMUState")?;
        call!(self, "fmi3FreeFMUState", f, (self.c, &mut state.ptr))
    }

    pub fn serialize_state(&self, state: &FmuState) -> Result<Vec<u8>> {
        let size = self.state_fn(
            self.lib.serialized_fmu_state_size,
            "fmi3SerializedFMUStateSize",
        )?;
        let ser = self.state_fn(self.lib.serialize_fmu_state, "fmi3SerializeFMUState")?;
        let mut n = 0usize;
        call!(
            self,
            "fmi3SerializedFMUStateSize",
            size,
            (self.c, state.ptr, &mut n)
        )?;
        let mut bytes = vec![0u8; n];
        call!(
            self,
            "fmi3SerializeFMUState",
            ser,
            (self.c, state.ptr, bytes.as_mut_ptr(), n)
        )?;
        Ok(bytes)
    }

    pub fn deserialize_state(&self, bytes: &[u8], time: f64) -> Result<FmuState> {
        let f = self.state_fn(self.lib.deserialize_fmu_state, "fmi3DeserializeFMUState")?;
        let mut p: fmi3FMUState = std::ptr::null_mut();
        call!(
            self,
            "fmi3DeserializeFMUState",
            f,
            (self.c, bytes.as_ptr(), bytes.len(), &mut p)
        )?;
        Ok(FmuState { ptr: p, time })
    }

    pub fn directional_derivative(
        &self,
        unknowns: &[u32],
        knowns: &[u32],
        dv_known: &[f64],
        dv_unknown: &mut [f64],
    ) -> Result<()> {
        let f = self.state_fn(
            self.lib.get_directional_derivative,
            "fmi3GetDirectionalDerivative",
        )?;
        let scalar = |vrs: &[u32]| -> Result<Vec<u32>> {
            vrs.iter()
                .map(|&vr| match self.element(vr)? {
                    e if e.size == 1 => Ok(e.vr),
                    _ => Err(self.unsupported(
                        "directional derivatives of array elements (this importer asks for scalars)",
                    )),
                })
                .collect()
        };
        let (u, k) = (scalar(unknowns)?, scalar(knowns)?);
        call!(
            self,
            "fmi3GetDirectionalDerivative",
            f,
            (
                self.c,
                u.as_ptr(),
                u.len(),
                k.as_ptr(),
                k.len(),
                dv_known.as_ptr(),
                dv_known.len(),
                dv_unknown.as_mut_ptr(),
                dv_unknown.len()
            )
        )
    }

    // ---- events and clocks ----

    /// The next tick of the periodic input clocks after `t` (within a relative 1e-10), if any.
    fn next_tick(&self, t: f64) -> Option<f64> {
        let t0 = self.start_time.get();
        let tol = 1e-10 * t.abs().max(1.0);
        self.view
            .clocks
            .iter()
            .map(|c| {
                let k = ((t + tol - t0 - c.shift) / c.interval).floor() + 1.0;
                t0 + c.shift + k.max(0.0) * c.interval
            })
            .fold(None, |m: Option<f64>, x| Some(m.map_or(x, |m| m.min(x))))
    }

    /// Activates the periodic input clocks with a tick at the current time (once per time).
    fn activate_clocks(&self) -> Result<()> {
        let t = self.time.get();
        if self.view.clocks.is_empty() || self.clocks_done_at.get() == t {
            return Ok(());
        }
        self.clocks_done_at.set(t);
        let (t0, tol) = (self.start_time.get(), 1e-10 * t.abs().max(1.0));
        let due: Vec<u32> = self
            .view
            .clocks
            .iter()
            .filter(|c| {
                let k = ((t - t0 - c.shift) / c.interval).round();
                k >= 0.0 && (t0 + c.shift + k * c.interval - t).abs() <= tol
            })
            .map(|c| c.vr)
            .collect();
        if due.is_empty() {
            return Ok(());
        }
        let f = self
            .lib
            .set_clock
            .ok_or_else(|| self.unsupported("the FMU declares clocks but has no fmi3SetClock"))?;
        let on = vec![fmi3ClockActive; due.len()];
        call!(
            self,
            "fmi3SetClock",
            f,
            (self.c, due.as_ptr(), due.len(), on.as_ptr())
        )
    }

    /// One `fmi3UpdateDiscreteStates` (the clocks due now activated first), as the FMI 2.0
    /// event info; `nextEventTime` is the FMU's or the next clock tick, whichever is first.
    pub fn new_discrete_states(&self) -> Result<fmi2EventInfo> {
        self.activate_clocks()?;
        let mut f = [0u8; 5];
        let mut next = 0.0;
        let [a, b, c, d, e] = &mut f;
        call!(
            self,
            "fmi3UpdateDiscreteStates",
            self.lib.update_discrete_states,
            (self.c, a, b, c, d, e, &mut next)
        )?;
        let fmu_next = (f[4] != 0).then_some(next);
        let tick = self.next_tick(self.time.get());
        let next = match (fmu_next, tick) {
            (Some(a), Some(b)) => Some(a.min(b)),
            (a, b) => a.or(b),
        };
        self.next_event.set(next);
        Ok(fmi2EventInfo {
            newDiscreteStatesNeeded: c_int::from(f[0] != 0),
            terminateSimulation: c_int::from(f[1] != 0),
            nominalsOfContinuousStatesChanged: c_int::from(f[2] != 0),
            valuesOfContinuousStatesChanged: c_int::from(f[3] != 0),
            nextEventTimeDefined: c_int::from(next.is_some()),
            nextEventTime: next.unwrap_or(0.0),
        })
    }

    /// The event iteration at the current time; records a stop.
    fn event_iteration(&self) -> Result<()> {
        for _ in 0..1000 {
            let info = self.new_discrete_states()?;
            if info.terminateSimulation != 0 {
                self.stopped_at.set(Some(self.time.get()));
                return Ok(());
            }
            if info.newDiscreteStatesNeeded == 0 {
                return Ok(());
            }
        }
        Err(self.unsupported(&format!(
            "the event iteration at t = {} does not end (1000 passes)",
            self.time.get()
        )))
    }

    pub fn enter_event_mode(&self) -> Result<()> {
        call!(
            self,
            "fmi3EnterEventMode",
            self.lib.enter_event_mode,
            (self.c)
        )
    }

    pub fn enter_continuous_time_mode(&self) -> Result<()> {
        let f = self.state_fn(
            self.lib.enter_continuous_time_mode,
            "fmi3EnterContinuousTimeMode",
        )?;
        call!(self, "fmi3EnterContinuousTimeMode", f, (self.c))
    }

    fn enter_step_mode(&self) -> Result<()> {
        let f = self.state_fn(self.lib.enter_step_mode, "fmi3EnterStepMode")?;
        call!(self, "fmi3EnterStepMode", f, (self.c))
    }

    // ---- Co-Simulation ----

    /// `fmi3DoStep` from `t` to `t + h`, with the events (early returns, time events, clock
    /// ticks) handled at their times in Event Mode (see the module docs). A stop is a
    /// discard ([`Error::is_discard`]) with the time in `last_successful_time`.
    pub fn do_step(&self, t: f64, h: f64, no_set_prior: bool) -> Result<()> {
        let f = self
            .lib
            .do_step
            .filter(|_| self.interface == Interface::CoSimulation)
            .ok_or_else(|| self.unsupported("not a Co-Simulation instance"))?;
        if self.stopped_at.get().is_some() {
            return Err(self.error("fmi3DoStep", TERMINATED));
        }
        let target = t + h;
        let eps = 1e-10 * target.abs().max(1.0);
        let mut tc = t;
        self.time.set(t);
        for _ in 0..100_000 {
            // End at the next time event or clock tick inside the step.
            let end = match self.next_event.get() {
                Some(te) if self.event_mode && te > tc + eps && te < target - eps => te,
                _ => target,
            };
            let (mut ev, mut term, mut early, mut last) = (0u8, 0u8, 0u8, 0.0);
            call!(
                self,
                "fmi3DoStep",
                f,
                (
                    self.c,
                    tc,
                    end - tc,
                    u8::from(no_set_prior),
                    &mut ev,
                    &mut term,
                    &mut early,
                    &mut last
                )
            )?;
            let reached = if early != 0 || term != 0 { last } else { end };
            self.time.set(reached);
            if term != 0 {
                self.stopped_at.set(Some(reached));
                return Err(self.error("fmi3DoStep", TERMINATED));
            }
            let time_event = self.next_event.get().is_some_and(|te| te <= reached + eps);
            if self.event_mode && (ev != 0 || time_event) {
                self.enter_event_mode()?;
                self.event_iteration()?;
                if let Some(ts) = self.stopped_at.get() {
                    self.time.set(ts);
                    return Err(self.error("fmi3UpdateDiscreteStates", TERMINATED));
                }
                self.enter_step_mode()?;
            }
            if reached >= target - eps {
                self.time.set(target);
                return Ok(());
            }
            if (reached.is_nan() || reached <= tc) && ev == 0 && !time_event {
                return Err(self.unsupported(&format!(
                    "fmi3DoStep returned early at t = {reached} without progress or an event"
                )));
            }
            tc = reached;
        }
        Err(self.unsupported("fmi3DoStep: more than 100000 early returns in one step"))
    }

    pub fn last_successful_time(&self) -> Result<f64> {
        Ok(self.stopped_at.get().unwrap_or(self.time.get()))
    }

    pub fn terminated_status(&self) -> Result<bool> {
        Ok(self.stopped_at.get().is_some())
    }

    pub fn set_real_input_derivatives(
        &self,
        _vrs: &[u32],
        _order: &[i32],
        _values: &[f64],
    ) -> Result<()> {
        Err(self.unsupported(
            "FMI 3.0 has no input derivatives (fmi2SetRealInputDerivatives); inputs are held over a step",
        ))
    }

    // ---- Model Exchange ----

    fn me_fn<T>(&self, f: Option<T>, name: &str) -> Result<T> {
        f.filter(|_| self.interface == Interface::ModelExchange)
            .ok_or_else(|| self.unsupported(&format!("{name}: not a Model Exchange instance")))
    }

    #[inline]
    pub fn set_time(&self, t: f64) -> Result<()> {
        let f = self.me_fn(self.lib.set_time, "fmi3SetTime")?;
        self.time.set(t);
        call!(self, "fmi3SetTime", f, (self.c, t))
    }

    #[inline]
    pub fn set_continuous_states(&self, x: &[f64]) -> Result<()> {
        let f = self.me_fn(self.lib.set_continuous_states, "fmi3SetContinuousStates")?;
        call!(
            self,
            "fmi3SetContinuousStates",
            f,
            (self.c, x.as_ptr(), x.len())
        )
    }

    pub fn get_continuous_states(&self, x: &mut [f64]) -> Result<()> {
        let f = self.me_fn(self.lib.get_continuous_states, "fmi3GetContinuousStates")?;
        call!(
            self,
            "fmi3GetContinuousStates",
            f,
            (self.c, x.as_mut_ptr(), x.len())
        )
    }

    #[inline]
    pub fn get_derivatives(&self, dx: &mut [f64]) -> Result<()> {
        let f = self.me_fn(
            self.lib.get_continuous_state_derivatives,
            "fmi3GetContinuousStateDerivatives",
        )?;
        call!(
            self,
            "fmi3GetContinuousStateDerivatives",
            f,
            (self.c, dx.as_mut_ptr(), dx.len())
        )
    }

    #[inline]
    pub fn get_event_indicators(&self, z: &mut [f64]) -> Result<()> {
        let f = self.me_fn(self.lib.get_event_indicators, "fmi3GetEventIndicators")?;
        call!(
            self,
            "fmi3GetEventIndicators",
            f,
            (self.c, z.as_mut_ptr(), z.len())
        )
    }

    pub fn get_nominals(&self, x: &mut [f64]) -> Result<()> {
        let f = self.me_fn(
            self.lib.get_nominals_of_continuous_states,
            "fmi3GetNominalsOfContinuousStates",
        )?;
        call!(
            self,
            "fmi3GetNominalsOfContinuousStates",
            f,
            (self.c, x.as_mut_ptr(), x.len())
        )
    }

    pub fn completed_integrator_step(&self, no_set_prior: bool) -> Result<(bool, bool)> {
        let f = self.me_fn(
            self.lib.completed_integrator_step,
            "fmi3CompletedIntegratorStep",
        )?;
        let (mut e, mut t) = (0u8, 0u8);
        call!(
            self,
            "fmi3CompletedIntegratorStep",
            f,
            (self.c, u8::from(no_set_prior), &mut e, &mut t)
        )?;
        Ok((e != 0, t != 0))
    }
}

impl Drop for Instance3 {
    fn drop(&mut self) {
        if self.fatal.get() {
            // The standard forbids any further call after fmi3Fatal; the instance leaks.
            return;
        }
        guard::enter("fmi3FreeInstance", &self.label);
        // SAFETY: the live instance from fmi3Instantiate of this library, freed once.
        unsafe { (self.lib.free_instance)(self.c) };
        guard::leave();
    }
}
