//! Little-endian fields at explicit offsets: the only place bytes become numbers.

/// Reads fields of a buffer whose length the caller has checked.
pub(crate) struct Reader<'a> {
    b: &'a [u8],
}

impl<'a> Reader<'a> {
    pub(crate) fn new(b: &'a [u8]) -> Self {
        Self { b }
    }

    fn bytes<const N: usize>(&self, at: usize) -> [u8; N] {
        self.b[at..at + N].try_into().expect("N bytes")
    }

    #[cfg(test)]
    pub(crate) fn u8(&self, at: usize) -> u8 {
        self.b[at]
    }

    pub(crate) fn bool(&self, at: usize) -> bool {
        self.b[at] != 0
    }

    pub(crate) fn u16(&self, at: usize) -> u16 {
        u16::from_le_bytes(self.bytes(at))
    }

    pub(crate) fn u32(&self, at: usize) -> u32 {
        u32::from_le_bytes(self.bytes(at))
    }

    pub(crate) fn u64(&self, at: usize) -> u64 {
        u64::from_le_bytes(self.bytes(at))
    }

    pub(crate) fn f64(&self, at: usize) -> f64 {
        f64::from_le_bytes(self.bytes(at))
    }

    /// `N` consecutive f64 from `at`.
    pub(crate) fn f64s<const N: usize>(&self, at: usize) -> [f64; N] {
        std::array::from_fn(|i| self.f64(at + 8 * i))
    }
}

/// Writes fields into a fixed buffer at explicit offsets.
pub(crate) struct Writer<'a> {
    b: &'a mut [u8],
}

impl<'a> Writer<'a> {
    pub(crate) fn new(b: &'a mut [u8]) -> Self {
        Self { b }
    }

    pub(crate) fn u8(&mut self, at: usize, v: u8) {
        self.b[at] = v;
    }

    pub(crate) fn u64(&mut self, at: usize, v: u64) {
        self.b[at..at + 8].copy_from_slice(&v.to_le_bytes());
    }

    pub(crate) fn f32(&mut self, at: usize, v: f32) {
        self.b[at..at + 4].copy_from_slice(&v.to_le_bytes());
    }

    /// `v` as consecutive f32 (rounded from f64, as the robot's `floatarray`) from `at`;
    /// returns the offset after the last.
    pub(crate) fn f32s(&mut self, at: usize, v: &[f64]) -> usize {
        for (i, x) in v.iter().enumerate() {
            self.f32(at + 4 * i, *x as f32);
        }
        at + 4 * v.len()
    }

    /// `v` as consecutive bools (one byte each) from `at`.
    pub(crate) fn bools(&mut self, at: usize, v: &[bool]) {
        for (i, x) in v.iter().enumerate() {
            self.b[at + i] = u8::from(*x);
        }
    }
}
