//! The master's logger: messages through the FMI logger callback.

use std::ffi::CString;
use std::os::raw::c_int;

use crate::ffi::*;

/// The master's logger.
pub struct Logger {
    callback: fmi2CallbackLogger,
    env: fmi2ComponentEnvironment,
    instance_name: CString,
    /// Whether debug messages (events, steps) are logged.
    pub debug: bool,
}

impl Logger {
    /// A logger calling `callback` (may be None) with `env`.
    pub fn new(
        callback: fmi2CallbackLogger,
        env: fmi2ComponentEnvironment,
        instance_name: &str,
        debug: bool,
    ) -> Self {
        Logger {
            callback,
            env,
            instance_name: c_string(instance_name),
            debug,
        }
    }

    /// Logs `message` with `status` under `category`.
    pub fn log(&self, status: fmi2Status, category: &str, message: &str) {
        if let Some(cb) = self.callback {
            let category = c_string(category);
            let message = c_string(message);
            // SAFETY: the callback is the master's fmi2CallbackLogger; it is called with the
            // format "%s" and exactly one variadic argument, a valid NUL-terminated string, so
            // the master's printf-style formatting reads only what we pass.
            unsafe {
                cb(
                    self.env,
                    self.instance_name.as_ptr(),
                    status as c_int,
                    category.as_ptr(),
                    c"%s".as_ptr(),
                    message.as_ptr(),
                )
            }
        }
    }

    /// Logs a debug message (only when debug logging is on).
    pub fn debug(&self, category: &str, message: impl FnOnce() -> String) {
        if self.debug {
            self.log(fmi2Status::fmi2OK, category, &message());
        }
    }
}

/// A C string from any text (interior NULs become spaces).
pub fn c_string(s: &str) -> CString {
    CString::new(s.replace('\0', " ")).unwrap_or_default()
}
