//! What both ABIs ([`abi`](crate::abi) for FMI 2.0, [`abi3`](crate::abi3) for FMI 3.0) share,
//! written once: the call wrapper (pointer check, the call-sequence table, `catch_unwind`,
//! logging the failure), checked C arguments, instantiation (name, resources, the model's
//! identity), and saved FMU states as C pointers.
//!
//! Every function here trusts the importer's pointers as far as the standard says it may;
//! each `unsafe` block says what it relies on.

use std::ffi::CStr;
use std::os::raw::{c_char, c_void};
use std::panic::{catch_unwind, AssertUnwindSafe};
use std::path::PathBuf;

use super::fsm::{Mask, Phase};
use super::instance::{Failure, Instance, Interface, Logger, Outcome, Saved, Status, Version};
use super::layout::Layout;
use super::layout3::Layout3;
use super::Exported;

/// An instance of the model `E`.
pub type Inst<E> = Instance<<E as Exported>::System>;

/// One row of a call-sequence table ([`fsm`](crate::fsm), [`fsm3`](crate::fsm3)).
pub trait CallTable: Copy {
    /// The C name, for messages.
    fn c_name(self) -> &'static str;
    /// The phases in which the standard allows the call.
    fn allowed(self) -> Mask;
    /// The one interface that may call it, if it belongs to one.
    fn interface(self) -> Option<Interface>;
    /// Why the call is never allowed for this FMU (a capability it does not have), if so.
    fn never(self) -> Option<&'static str> {
        None
    }
    /// The FMI version of the table.
    fn version(self) -> Version;
}

fn human(i: Interface) -> &'static str {
    match i {
        Interface::ModelExchange => "Model Exchange",
        Interface::CoSimulation => "Co-Simulation",
    }
}

/// The message of a panic payload.
pub fn panic_message(p: &(dyn std::any::Any + Send)) -> String {
    if let Some(s) = p.downcast_ref::<&str>() {
        s.to_string()
    } else if let Some(s) = p.downcast_ref::<String>() {
        s.clone()
    } else {
        "a panic with a non-string payload".into()
    }
}

/// The instance behind `c`, or None.
///
/// # Safety
/// `c` must be NULL or a pointer returned by an instantiate function of model `E` and not
/// yet freed, with no reference to the instance alive.
pub unsafe fn instance<'a, E: Exported>(c: *mut c_void) -> Option<&'a mut Inst<E>> {
    // SAFETY: per the contract, a non-NULL `c` points at a live instance; the magic check
    // catches some misuse (a pointer of another kind) at no cost.
    unsafe {
        if !Inst::<E>::check_magic(c) {
            return None;
        }
        Some(&mut *(c as *mut Inst<E>))
    }
}

/// Runs `f` on the instance behind `c` after the pointer and call-sequence checks; a failure
/// is logged (prefixed with the C name of the call) and its phase entered, a panic becomes
/// `Fatal`.
///
/// # Safety
/// As for [`instance`].
pub unsafe fn with<E: Exported, C: CallTable>(
    c: *mut c_void,
    call: C,
    f: impl FnOnce(&mut Inst<E>) -> Outcome,
) -> Status {
    // SAFETY: forwarded contract.
    let Some(inst) = (unsafe { instance::<E>(c) }) else {
        // No instance: nobody to log to.
        return Status::Error;
    };
    let version = call.version();
    let result = catch_unwind(AssertUnwindSafe(|| {
        match call.interface() {
            Some(i) if i != inst.interface => {
                return Err(Failure::usage(format!(
                    "{} is a {} function; this instance was created for {}",
                    call.c_name(),
                    human(i),
                    human(inst.interface)
                )))
            }
            _ => {}
        }
        if !call.allowed().contains(inst.phase) {
            return Err(Failure::usage(match call.never() {
                Some(why) => format!("{} is not available: {why}", call.c_name()),
                None => format!(
                    "{} is not allowed in state {} (allowed in: {})",
                    call.c_name(),
                    inst.phase.name(version),
                    call.allowed().describe_for(version)
                ),
            }));
        }
        f(inst).map_err(|mut e| {
            if !e.message.starts_with("fmi") {
                e.message = format!("{}: {}", call.c_name(), e.message);
            }
            e
        })
    }));
    match result {
        Ok(Ok(status)) => status,
        Ok(Err(failure)) => {
            inst.log.log(
                failure.status,
                failure.status.log_category(),
                &failure.message,
            );
            if let Some(p) = failure.enter {
                inst.phase = p;
            }
            failure.status
        }
        Err(payload) => {
            inst.phase = Phase::Fatal;
            inst.log.log(
                Status::Fatal,
                "logStatusFatal",
                &format!(
                    "{}: the model panicked: {}; the instance is unusable, free it",
                    call.c_name(),
                    panic_message(payload.as_ref())
                ),
            );
            Status::Fatal
        }
    }
}

/// Checks an array argument: NULL is allowed only when `n == 0`.
pub(crate) fn array<'a, T>(p: *const T, n: usize, what: &str) -> Outcome<&'a [T]> {
    if n == 0 {
        return Ok(&[]);
    }
    if p.is_null() {
        return Err(Failure::usage(format!(
            "{what} is NULL but its length is {n}"
        )));
    }
    // SAFETY: the master passes an array of `n` elements (FMI contract), checked non-NULL.
    Ok(unsafe { std::slice::from_raw_parts(p, n) })
}

/// Checks an output array argument: NULL is allowed only when `n == 0`.
pub(crate) fn array_mut<'a, T>(p: *mut T, n: usize, what: &str) -> Outcome<&'a mut [T]> {
    if n == 0 {
        return Ok(&mut []);
    }
    if p.is_null() {
        return Err(Failure::usage(format!(
            "{what} is NULL but its length is {n}"
        )));
    }
    // SAFETY: as in `array`; the master owns the buffer and does not alias it during the call.
    Ok(unsafe { std::slice::from_raw_parts_mut(p, n) })
}

/// Writes `value` through an output pointer, or fails naming it when it is NULL.
pub(crate) fn out<T>(p: *mut T, value: T, what: &str) -> Outcome<()> {
    if p.is_null() {
        return Err(Failure::usage(format!("{what} is NULL")));
    }
    // SAFETY: a non-NULL output argument points at a writable `T` (FMI contract).
    unsafe { p.write(value) };
    Ok(())
}

// -------------------------------------------------------------------------------------------
// Model Exchange calls whose arguments are the same in both versions (`fmi2Real` and
// `fmi3Float64` are `f64`); each ABI passes its call and its Boolean type.

/// `fmi*CompletedIntegratorStep`: the two flags through non-NULL output pointers.
///
/// # Safety
/// As for [`instance`]; the output pointers are NULL or writable.
pub unsafe fn completed_integrator_step<E: Exported, C: CallTable, B: From<bool>>(
    c: *mut c_void,
    call: C,
    enter_event_mode: *mut B,
    terminate: *mut B,
) -> Status {
    // SAFETY: forwarded contract.
    unsafe {
        with::<E, C>(c, call, |inst| {
            if enter_event_mode.is_null() || terminate.is_null() {
                return Err(Failure::usage(
                    "enterEventMode or terminateSimulation is NULL",
                ));
            }
            let (event, stop) = inst.completed_integrator_step()?;
            *enter_event_mode = event.into();
            *terminate = stop.into();
            Ok(Status::Ok)
        })
    }
}

/// `fmi*SetContinuousStates`.
///
/// # Safety
/// As for [`instance`]; `x` (named `what` in messages) is NULL or holds `n` values.
pub unsafe fn set_continuous_states<E: Exported, C: CallTable>(
    c: *mut c_void,
    call: C,
    x: *const f64,
    n: usize,
    what: &str,
) -> Status {
    // SAFETY: forwarded contract.
    unsafe {
        with::<E, C>(c, call, |inst| {
            inst.set_continuous_states(array(x, n, what)?)
        })
    }
}

/// The vector getters (`fmi*GetDerivatives`, `...EventIndicators`, `...ContinuousStates`,
/// `...NominalsOfContinuousStates`): `get` fills the checked array named `what`.
///
/// # Safety
/// As for [`instance`]; `x` is NULL or has room for `n` values.
pub unsafe fn get_vector<E: Exported, C: CallTable>(
    c: *mut c_void,
    call: C,
    x: *mut f64,
    n: usize,
    what: &str,
    get: fn(&mut Inst<E>, &mut [f64]) -> Outcome,
) -> Status {
    // SAFETY: forwarded contract.
    unsafe { with::<E, C>(c, call, |inst| get(inst, array_mut(x, n, what)?)) }
}

/// Decodes a resource URI (`file:/path`, `file:///path` or `file://localhost/path`, with
/// percent-encoding) into a path.
pub fn resource_path(uri: &str) -> Option<PathBuf> {
    let rest = uri.strip_prefix("file:")?;
    let path = if let Some(r) = rest.strip_prefix("//") {
        // Authority: empty or localhost.
        let slash = r.find('/')?;
        let (host, p) = r.split_at(slash);
        if !(host.is_empty() || host.eq_ignore_ascii_case("localhost")) {
            return None;
        }
        p
    } else if rest.starts_with('/') {
        rest
    } else {
        return None;
    };
    let bytes = path.as_bytes();
    let mut out = Vec::with_capacity(bytes.len());
    let mut i = 0;
    while i < bytes.len() {
        if bytes[i] == b'%' && i + 2 < bytes.len() {
            let hex = std::str::from_utf8(&bytes[i + 1..i + 3]).ok()?;
            out.push(u8::from_str_radix(hex, 16).ok()?);
            i += 3;
        } else if bytes[i] == b'%' {
            return None;
        } else {
            out.push(bytes[i]);
            i += 1;
        }
    }
    Some(PathBuf::from(String::from_utf8(out).ok()?))
}

/// A C string argument as UTF-8 (None for NULL or invalid UTF-8).
///
/// # Safety
/// `p` is NULL or a NUL-terminated string.
pub unsafe fn opt_str<'a>(p: *const c_char) -> Option<&'a str> {
    if p.is_null() {
        None
    } else {
        // SAFETY: a non-NULL FMI string is NUL-terminated (FMI contract).
        unsafe { CStr::from_ptr(p) }.to_str().ok()
    }
}

/// What an instantiate function was given, version-neutral.
pub struct NewInstance<'a> {
    /// The C name of the function.
    pub call: &'static str,
    /// `instanceName`.
    pub name: Option<&'a str>,
    /// The resources: FMI 2.0 `fmuResourceLocation` (a `file:` URI) or FMI 3.0
    /// `resourcePath` (a path).
    pub resources: Option<Resources<'a>>,
    /// The interface.
    pub interface: Interface,
}

/// Where an instance's resources are.
pub enum Resources<'a> {
    /// A `file:` URI (FMI 2.0).
    Uri(&'a str),
    /// An absolute path (FMI 3.0).
    Path(&'a str),
}

/// Creates an instance of `E`: checks the name, decodes the resources, loads the system,
/// builds its layout and lets `identify` check the model's identity (GUID or token) and
/// finish the instance. Failures are logged through `log` (made for the given name) and
/// give NULL; a panic in the model is caught.
pub fn instantiate<E: Exported>(
    args: NewInstance<'_>,
    log: impl Fn(&str) -> Logger,
    identify: impl FnOnce(&Layout, &E::System) -> Result<Option<Layout3>, String>,
    finish: impl FnOnce(&mut Inst<E>),
) -> *mut c_void {
    let call = args.call;
    let early = log(args.name.unwrap_or(""));
    let result = catch_unwind(AssertUnwindSafe(|| -> Result<*mut c_void, String> {
        let Some(name) = args.name else {
            return Err(format!("{call}: instanceName is NULL"));
        };
        if name.trim().is_empty() {
            return Err(format!("{call}: instanceName is empty"));
        }
        let resources = match args.resources {
            None | Some(Resources::Uri("")) | Some(Resources::Path("")) => None,
            Some(Resources::Path(p)) => Some(PathBuf::from(p)),
            Some(Resources::Uri(uri)) => match resource_path(uri) {
                Some(p) => Some(p),
                None => {
                    early.log(
                        Status::Warning,
                        "logStatusWarning",
                        &format!("{call}: the resource location '{uri}' is not a file: URI; resources are unavailable"),
                    );
                    None
                }
            },
        };
        let (sys, options) = E::load(resources.as_deref()).map_err(|e| format!("{call}: {e}"))?;
        let layout = Layout::new(&sys, &options);
        let layout3 = identify(&layout, &sys).map_err(|e| format!("{call}: {e}"))?;
        let mut inst = Instance::new(sys, layout, options, args.interface, log(name))
            .map_err(|e| format!("{call}: {e}"))?;
        inst.resources = resources;
        if let Some(l3) = layout3 {
            inst.version = Version::Fmi3;
            inst.layout3 = Some(l3);
        }
        finish(&mut inst);
        inst.configure_clocks()
            .map_err(|e| format!("{call}: {e}"))?;
        Ok(Box::into_raw(inst) as *mut c_void)
    }));
    match result {
        Ok(Ok(c)) => c,
        Ok(Err(message)) => {
            early.log(Status::Error, "logStatusError", &message);
            std::ptr::null_mut()
        }
        Err(p) => {
            early.log(
                Status::Fatal,
                "logStatusFatal",
                &format!("{call}: the model panicked: {}", panic_message(p.as_ref())),
            );
            std::ptr::null_mut()
        }
    }
}

/// Frees an instance (NULL and foreign pointers are ignored).
///
/// # Safety
/// As for [`instance`]; `c` is not used afterwards.
pub unsafe fn free_instance<E: Exported>(c: *mut c_void) {
    // SAFETY: contract above.
    if unsafe { instance::<E>(c) }.is_none() {
        return;
    }
    // Dropping runs model code (the system's Drop): keep a panic inside.
    let _ = catch_unwind(AssertUnwindSafe(|| {
        // SAFETY: `c` came from Box::into_raw in `instantiate` and is freed once.
        drop(unsafe { Box::from_raw(c as *mut Inst<E>) });
    }));
}

// -------------------------------------------------------------------------------------------
// Saved FMU states as C pointers (`fmi2FMUstate`, `fmi3FMUState`).

const STATE_MAGIC: u64 = 0x5354_4154_4544_524b; // "KRDETATS"

/// A saved FMU state as handed to the master.
struct SavedState {
    magic: u64,
    state: Saved,
}

/// # Safety
/// `s` is NULL or a state made by this module and not yet freed.
unsafe fn saved<'a>(s: *mut c_void) -> Option<&'a mut SavedState> {
    if s.is_null() {
        return None;
    }
    // SAFETY: contract above; the magic check rejects some foreign pointers.
    let st = unsafe { &mut *(s as *mut SavedState) };
    (st.magic == STATE_MAGIC).then_some(st)
}

/// Stores `state` in `*ptr`: overwritten when it is one of ours, else a new state.
///
/// # Safety
/// `ptr` is non-NULL and points at NULL or a state of this module.
unsafe fn store(ptr: *mut *mut c_void, state: Saved) {
    // SAFETY: contract above.
    unsafe {
        match saved(*ptr) {
            Some(existing) => existing.state = state,
            None => {
                *ptr = Box::into_raw(Box::new(SavedState {
                    magic: STATE_MAGIC,
                    state,
                })) as *mut c_void
            }
        }
    }
}

/// `GetFMUstate`: a new state, or `*state` overwritten when it is one of ours.
///
/// # Safety
/// `state` is NULL or points at NULL or a state pointer of this FMU.
pub unsafe fn get_state<S: drake_core::System>(
    inst: &mut Instance<S>,
    state: *mut *mut c_void,
) -> Outcome {
    if state.is_null() {
        return Err(Failure::usage("FMUState is NULL"));
    }
    // SAFETY: checked non-NULL; contract above. One of our states is saved over in place
    // (its buffers reused), else a new one is made.
    unsafe {
        match saved(*state) {
            Some(existing) => {
                inst.save_over(&mut existing.state)?;
            }
            None => store(state, inst.save()?),
        }
    }
    Ok(Status::Ok)
}

/// `SetFMUstate`.
///
/// # Safety
/// `state` is NULL or a state pointer.
pub unsafe fn set_state<S: drake_core::System>(
    inst: &mut Instance<S>,
    state: *mut c_void,
) -> Outcome {
    // SAFETY: contract above.
    let Some(s) = (unsafe { saved(state) }) else {
        return Err(Failure::usage(
            "FMUState is NULL or not a state of this FMU",
        ));
    };
    inst.restore(&s.state)
}

/// `FreeFMUstate`: frees `*state` and sets it to NULL (NULL is a no-op).
///
/// # Safety
/// `state` is NULL or points at NULL or a state pointer.
pub unsafe fn free_state(state: *mut *mut c_void) -> Outcome {
    // SAFETY: contract above.
    unsafe {
        if state.is_null() || (*state).is_null() {
            return Ok(Status::Ok);
        }
        let Some(s) = saved(*state) else {
            return Err(Failure::usage("not a state of this FMU"));
        };
        s.magic = 0;
        drop(Box::from_raw(*state as *mut SavedState));
        *state = std::ptr::null_mut();
    }
    Ok(Status::Ok)
}

/// `SerializedFMUstateSize`.
///
/// # Safety
/// `state` is NULL or a state pointer; `size` is NULL or writable.
pub unsafe fn state_size(state: *mut c_void, size: *mut usize) -> Outcome {
    // SAFETY: contract above.
    let Some(s) = (unsafe { saved(state) }) else {
        return Err(Failure::usage(
            "FMUState is NULL or not a state of this FMU",
        ));
    };
    out(size, s.state.to_bytes().len(), "size")?;
    Ok(Status::Ok)
}

/// `SerializeFMUstate`.
///
/// # Safety
/// `state` is NULL or a state pointer; `buf` holds `size` bytes.
pub unsafe fn serialize(state: *mut c_void, buf: *mut u8, size: usize) -> Outcome {
    // SAFETY: contract above.
    let Some(s) = (unsafe { saved(state) }) else {
        return Err(Failure::usage(
            "FMUState is NULL or not a state of this FMU",
        ));
    };
    let bytes = s.state.to_bytes();
    if size < bytes.len() {
        return Err(Failure::usage(format!(
            "the buffer has {size} bytes, the state needs {}",
            bytes.len()
        )));
    }
    let dst = array_mut(buf, bytes.len(), "serializedState")?;
    dst.copy_from_slice(&bytes);
    Ok(Status::Ok)
}

/// `DeSerializeFMUstate`: reads and checks every field of the bytes (magic, version, model,
/// interface, sizes, codes) before storing the state.
///
/// # Safety
/// `buf` holds `size` bytes; `state` is NULL or points at NULL or a state pointer.
pub unsafe fn deserialize<S: drake_core::System>(
    inst: &Instance<S>,
    buf: *const u8,
    size: usize,
    state: *mut *mut c_void,
) -> Outcome {
    if state.is_null() {
        return Err(Failure::usage("FMUState is NULL"));
    }
    let read = inst.read_state(array(buf, size, "serializedState")?)?;
    // SAFETY: checked non-NULL; contract above.
    unsafe { store(state, read) };
    Ok(Status::Ok)
}

/// The body of the `drakeFmuWriteModelDescription*` functions of both FMI versions: builds
/// the model [`Exported::load`] reads from the resources folder `resources` (a path, NULL
/// for none), has `xml` describe it, and writes the description to `path`. Returns 0 on
/// success; else 1, with the message in `error` (NUL-terminated, truncated to `error_len`
/// bytes) when `error` is not NULL, else on stderr after `name`.
///
/// # Safety
/// `resources`, `path` and `date` are NULL or NUL-terminated strings; `error` is NULL or
/// points at `error_len` writable bytes.
pub unsafe fn write_description<E: Exported>(
    name: &str,
    resources: *const c_char,
    path: *const c_char,
    date: *const c_char,
    error: *mut c_char,
    error_len: usize,
    xml: impl FnOnce(&Layout, &E::System, &super::FmuOptions, Option<&str>) -> Result<String, String>,
) -> std::os::raw::c_int {
    let r = catch_unwind(AssertUnwindSafe(|| -> Result<(), String> {
        // SAFETY: contract above.
        let (resources, path, date) = unsafe { (opt_str(resources), opt_str(path), opt_str(date)) };
        let path = path.ok_or("path is NULL or not UTF-8")?;
        let (sys, options) = E::load(resources.map(std::path::Path::new))?;
        let layout = Layout::new(&sys, &options);
        let text = xml(&layout, &sys, &options, date)?;
        std::fs::write(path, text).map_err(|e| format!("writing {path}: {e}"))
    }));
    let message = match r {
        Ok(Ok(())) => return 0,
        Ok(Err(e)) => e,
        Err(p) => format!("the model panicked: {}", panic_message(p.as_ref())),
    };
    if error.is_null() || error_len == 0 {
        eprintln!("{name}: {message}");
    } else {
        let bytes = message.as_bytes();
        let n = bytes.len().min(error_len - 1);
        // SAFETY: `error` points at `error_len` writable bytes (contract above); n + 1 <= len.
        unsafe {
            std::ptr::copy_nonoverlapping(bytes.as_ptr(), error as *mut u8, n);
            *error.add(n) = 0;
        }
    }
    1
}

#[cfg(test)]
mod tests {
    use super::resource_path;
    use std::path::PathBuf;

    #[test]
    fn resource_uris() {
        assert_eq!(
            resource_path("file:///tmp/a%20b/res"),
            Some(PathBuf::from("/tmp/a b/res"))
        );
        assert_eq!(resource_path("file:/tmp/x"), Some(PathBuf::from("/tmp/x")));
        assert_eq!(
            resource_path("file://localhost/tmp/x"),
            Some(PathBuf::from("/tmp/x"))
        );
        assert_eq!(resource_path("http://x/y"), None);
        assert_eq!(resource_path("file:///bad%2"), None);
        assert_eq!(resource_path("file:///bad%zz"), None);
    }
}
