//! The byte format of saved FMU states (`fmi2GetFMUstate`, `fmi2SerializeFMUstate`,
//! `fmi3GetFMUState`, `fmi3SerializeFMUState`).
//!
//! Little-endian throughout:
//!
//! | bytes | field |
//! |---|---|
//! | 8  | magic `DRKFMUST` |
//! | 4  | format version (currently 3) |
//! | 4  | flags (bit 0: Co-Simulation instance) |
//! | 8  | total length in bytes, header included |
//! | 40 | the model's GUID (FMI 2.0) or instantiation token (FMI 3.0), ASCII, NUL-padded |
//! | .. | payload written by `Instance::save`: phase, sizes (checked), the experiment, the stop and pending-event flags, the inputs as set, parameters, and the simulator's whole stepping state ([`drake_core::SimulatorState`]: time, state, applied input, the integrator's step-size memory and cached derivative, the event memory and sample-hit counters) |
//!
//! A state is accepted only by an instance of the same model (GUID) and interface, with the
//! same format version, and only when its length matches exactly.

/// The magic number.
pub const MAGIC: &[u8; 8] = b"DRKFMUST";
/// The format version.
pub const VERSION: u32 = 3;
const GUID_LEN: usize = 40;
const HEADER: usize = 8 + 4 + 4 + 8 + GUID_LEN;

/// Writes a state.
pub struct Writer {
    buf: Vec<u8>,
}

impl Writer {
    /// A header for model `guid`.
    pub fn new(guid: &str, co_simulation: bool) -> Self {
        let mut buf = Vec::with_capacity(256);
        buf.extend_from_slice(MAGIC);
        buf.extend_from_slice(&VERSION.to_le_bytes());
        buf.extend_from_slice(&(co_simulation as u32).to_le_bytes());
        buf.extend_from_slice(&0u64.to_le_bytes());
        let mut g = [0u8; GUID_LEN];
        let b = guid.as_bytes();
        g[..b.len().min(GUID_LEN)].copy_from_slice(&b[..b.len().min(GUID_LEN)]);
        buf.extend_from_slice(&g);
        Writer { buf }
    }
    /// A u32.
    #[inline]
    pub fn u32(&mut self, v: u32) {
        self.buf.extend_from_slice(&v.to_le_bytes());
    }
    /// An i64.
    #[inline]
    pub fn i64(&mut self, v: i64) {
        self.buf.extend_from_slice(&v.to_le_bytes());
    }
    /// An f64 (bit pattern kept).
    #[inline]
    pub fn f64(&mut self, v: f64) {
        self.buf.extend_from_slice(&v.to_bits().to_le_bytes());
    }
    /// Several f64s.
    #[inline]
    pub fn f64s(&mut self, v: &[f64]) {
        self.buf.reserve(8 * v.len());
        for &x in v {
            self.f64(x);
        }
    }
    /// Sizes, checked on reading.
    #[inline]
    pub fn counts(&mut self, c: &[usize]) {
        for &n in c {
            self.u32(n as u32);
        }
    }
    /// The finished bytes (the length field filled in).
    pub fn finish(mut self) -> Vec<u8> {
        let len = self.buf.len() as u64;
        self.buf[16..24].copy_from_slice(&len.to_le_bytes());
        self.buf
    }
}

/// Reads a state, checking every field against the instance.
pub struct Reader<'a> {
    buf: &'a [u8],
    pos: usize,
}

impl<'a> Reader<'a> {
    /// Checks the header of `buf` against model `guid` and the interface.
    pub fn new(buf: &'a [u8], guid: &str, co_simulation: bool) -> Result<Self, String> {
        if buf.len() < HEADER {
            return Err(format!(
                "the FMU state has {} bytes, fewer than the {HEADER}-byte header",
                buf.len()
            ));
        }
        if &buf[..8] != MAGIC {
            return Err("the FMU state does not start with the magic number DRKFMUST".into());
        }
        let version = u32::from_le_bytes(buf[8..12].try_into().unwrap());
        if version != VERSION {
            return Err(format!(
                "the FMU state has format version {version}, this FMU reads version {VERSION}"
            ));
        }
        let flags = u32::from_le_bytes(buf[12..16].try_into().unwrap());
        if (flags & 1 == 1) != co_simulation {
            return Err(format!(
                "the FMU state was saved by a {} instance, this is a {} instance",
                if flags & 1 == 1 {
                    "Co-Simulation"
                } else {
                    "Model Exchange"
                },
                if co_simulation {
                    "Co-Simulation"
                } else {
                    "Model Exchange"
                }
            ));
        }
        let len = u64::from_le_bytes(buf[16..24].try_into().unwrap());
        if len != buf.len() as u64 {
            return Err(format!(
                "the FMU state says it has {len} bytes but {} were given",
                buf.len()
            ));
        }
        let g = &buf[24..24 + GUID_LEN];
        let end = g.iter().position(|&b| b == 0).unwrap_or(GUID_LEN);
        if &g[..end] != guid.as_bytes() {
            return Err(format!(
                "the FMU state belongs to model {}, not {guid}",
                String::from_utf8_lossy(&g[..end])
            ));
        }
        Ok(Reader { buf, pos: HEADER })
    }

    fn take(&mut self, n: usize) -> Result<&'a [u8], String> {
        if self.pos + n > self.buf.len() {
            return Err(format!("the FMU state is truncated at byte {}", self.pos));
        }
        let s = &self.buf[self.pos..self.pos + n];
        self.pos += n;
        Ok(s)
    }
    /// A u32.
    pub fn u32(&mut self) -> Result<u32, String> {
        Ok(u32::from_le_bytes(self.take(4)?.try_into().unwrap()))
    }
    /// An i64.
    pub fn i64(&mut self) -> Result<i64, String> {
        Ok(i64::from_le_bytes(self.take(8)?.try_into().unwrap()))
    }
    /// An f64.
    pub fn f64(&mut self) -> Result<f64, String> {
        Ok(f64::from_bits(u64::from_le_bytes(
            self.take(8)?.try_into().unwrap(),
        )))
    }
    /// `n` f64s.
    pub fn f64s(&mut self, n: usize) -> Result<Vec<f64>, String> {
        (0..n).map(|_| self.f64()).collect()
    }
    /// Checks the sizes.
    pub fn expect_counts(&mut self, c: &[usize]) -> Result<(), String> {
        for (k, &n) in c.iter().enumerate() {
            let got = self.u32()? as usize;
            if got != n {
                return Err(format!(
                    "the FMU state has size {got} where this model has {n} (field {k})"
                ));
            }
        }
        Ok(())
    }
    /// Checks that everything was read.
    pub fn end(&self) -> Result<(), String> {
        if self.pos != self.buf.len() {
            return Err(format!(
                "the FMU state has {} trailing bytes",
                self.buf.len() - self.pos
            ));
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn header_checks() {
        let mut w = Writer::new("{abc}", true);
        w.f64(1.5);
        let bytes = w.finish();
        let mut r = Reader::new(&bytes, "{abc}", true).unwrap();
        assert_eq!(r.f64().unwrap(), 1.5);
        r.end().unwrap();
        assert!(Reader::new(&bytes, "{abd}", true).is_err());
        assert!(Reader::new(&bytes, "{abc}", false).is_err());
        assert!(Reader::new(&bytes[..bytes.len() - 1], "{abc}", true).is_err());
        let mut bad = bytes.clone();
        bad[8] = 9;
        assert!(Reader::new(&bad, "{abc}", true).is_err());
    }
}
