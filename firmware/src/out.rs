//! Buffered text output over semihosting (`SYS_WRITE` to the host's stdout).

use core::fmt;
use cortex_m_semihosting::hio;

/// Collects text and hands it to the host in large writes (each semihosting
/// call is a trap into QEMU, so fewer is faster; it costs no guest time that
/// is measured).
#[derive(Debug)]
pub struct Out {
    buf: [u8; 2048],
    len: usize,
    failed: bool,
}

impl Out {
    /// An empty buffer.
    pub const fn new() -> Self {
        Out {
            buf: [0; 2048],
            len: 0,
            failed: false,
        }
    }

    /// Send what is buffered.
    pub fn flush(&mut self) {
        if self.len == 0 {
            return;
        }
        match hio::hstdout() {
            Ok(mut s) => {
                if s.write_all(&self.buf[..self.len]).is_err() {
                    self.failed = true;
                }
            }
            Err(()) => self.failed = true,
        }
        self.len = 0;
    }

    /// Whether a write to the host failed.
    pub fn failed(&self) -> bool {
        self.failed
    }
}

impl fmt::Write for Out {
    fn write_str(&mut self, s: &str) -> fmt::Result {
        let mut b = s.as_bytes();
        while !b.is_empty() {
            if self.len == self.buf.len() {
                self.flush();
            }
            let n = b.len().min(self.buf.len() - self.len);
            self.buf[self.len..self.len + n].copy_from_slice(&b[..n]);
            self.len += n;
            b = &b[n..];
        }
        Ok(())
    }
}
