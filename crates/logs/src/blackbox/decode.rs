//! The blackbox field encodings, as the "Blackbox logging internals" document of Betaflight and
//! INAV defines them (numbers are the header's encoding ids).

/// Why a read stopped.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(super) enum Stop {
    /// The bytes ran out inside the frame.
    Eof,
    /// The bytes cannot be what the encoder wrote (a variable-byte number over 5 bytes, a tag
    /// naming more fields than the group has, an unknown event).
    Bad,
}

pub(super) type R<T> = Result<T, Stop>;

/// A read position in one log's data.
pub(super) struct Cursor<'a> {
    pub(super) b: &'a [u8],
    pub(super) pos: usize,
}

impl Cursor<'_> {
    #[inline]
    pub(super) fn byte(&mut self) -> R<u8> {
        let v = *self.b.get(self.pos).ok_or(Stop::Eof)?;
        self.pos += 1;
        Ok(v)
    }

    pub(super) fn bytes(&mut self, n: usize) -> R<&[u8]> {
        let s = self.b.get(self.pos..self.pos + n).ok_or(Stop::Eof)?;
        self.pos += n;
        Ok(s)
    }

    /// Unsigned variable byte (1): seven bits per byte, least significant first, high bit set
    /// while more follow; at most five bytes for 32 bits.
    #[inline]
    pub(super) fn uvb(&mut self) -> R<u32> {
        let mut v: u32 = 0;
        for k in 0..5 {
            let c = self.byte()?;
            v |= ((c & 0x7F) as u32).wrapping_shl(7 * k);
            if c < 0x80 {
                return Ok(v);
            }
        }
        Err(Stop::Bad)
    }

    /// Signed variable byte (0): ZigZag, then unsigned variable byte.
    #[inline]
    pub(super) fn svb(&mut self) -> R<i32> {
        let u = self.uvb()?;
        Ok(((u >> 1) as i32) ^ -((u & 1) as i32))
    }

    /// Neg 14-bit (3): an unsigned variable byte holding a negated 14-bit value.
    pub(super) fn neg_14bit(&mut self) -> R<i32> {
        Ok(-sign_extend(self.uvb()? & 0x3FFF, 14))
    }

    /// TAG8_8SVB (6) for a group of `n` (1..=8) fields: a bitmask byte of the non-zero fields,
    /// then their signed variable bytes; a group of one is a bare signed variable byte.
    pub(super) fn tag8_8svb(&mut self, n: usize, out: &mut [i64; 8]) -> R<()> {
        if n == 1 {
            out[0] = self.svb()? as i64;
            return Ok(());
        }
        let mut header = self.byte()?;
        if n < 8 && header >> n != 0 {
            return Err(Stop::Bad);
        }
        for v in out.iter_mut().take(n) {
            *v = if header & 1 == 1 {
                self.svb()? as i64
            } else {
                0
            };
            header >>= 1;
        }
        Ok(())
    }

    /// TAG2_3S32 (7): three signed values whose size the top two bits of the lead byte select
    /// (2, 4 or 6 bits packed, or 8/16/24/32-bit little-endian per a 2-bit tag each).
    pub(super) fn tag2_3s32(&mut self, out: &mut [i64; 8]) -> R<()> {
        let lead = self.byte()?;
        match lead >> 6 {
            0 => {
                out[0] = sign_extend(((lead >> 4) & 3) as u32, 2) as i64;
                out[1] = sign_extend(((lead >> 2) & 3) as u32, 2) as i64;
                out[2] = sign_extend((lead & 3) as u32, 2) as i64;
            }
            1 => {
                out[0] = sign_extend((lead & 0x0F) as u32, 4) as i64;
                let b = self.byte()?;
                out[1] = sign_extend((b >> 4) as u32, 4) as i64;
                out[2] = sign_extend((b & 0x0F) as u32, 4) as i64;
            }
            2 => {
                out[0] = sign_extend((lead & 0x3F) as u32, 6) as i64;
                out[1] = sign_extend((self.byte()? & 0x3F) as u32, 6) as i64;
                out[2] = sign_extend((self.byte()? & 0x3F) as u32, 6) as i64;
            }
            _ => {
                let mut tags = lead & 0x3F;
                for v in out.iter_mut().take(3) {
                    let width = (tags & 3) as usize + 1;
                    tags >>= 2;
                    let b = self.bytes(width)?;
                    let mut u: u32 = 0;
                    for (k, &x) in b.iter().enumerate() {
                        u |= (x as u32) << (8 * k);
                    }
                    *v = sign_extend(u, 8 * width as u32) as i64;
                }
            }
        }
        Ok(())
    }

    /// TAG8_4S16 (8), data version 2: a byte of four 2-bit tags (0: zero, 1: 4 bits, 2: 8 bits,
    /// 3: 16 bits), then the values as a big-endian bit stream in nibbles.
    pub(super) fn tag8_4s16(&mut self, out: &mut [i64; 8]) -> R<()> {
        let tags = self.byte()?;
        // A pending low nibble of the last byte read, when the stream is mid-byte.
        let mut half: Option<u8> = None;
        for (i, v) in out.iter_mut().take(4).enumerate() {
            let nibbles = match (tags >> (2 * i)) & 3 {
                0 => 0,
                1 => 1,
                2 => 2,
                _ => 4,
            };
            let mut u: u32 = 0;
            for _ in 0..nibbles {
                let n = match half.take() {
                    Some(n) => n,
                    None => {
                        let b = self.byte()?;
                        half = Some(b & 0x0F);
                        b >> 4
                    }
                };
                u = (u << 4) | n as u32;
            }
            *v = if nibbles == 0 {
                0
            } else {
                sign_extend(u, 4 * nibbles) as i64
            };
        }
        Ok(())
    }
}

/// The `bits`-bit two's-complement value in the low bits of `u`.
#[inline]
fn sign_extend(u: u32, bits: u32) -> i32 {
    let shift = 32 - bits;
    ((u << shift) as i32) >> shift
}

#[cfg(test)]
mod tests {
    use super::*;

    fn cur(b: &[u8]) -> Cursor<'_> {
        Cursor { b, pos: 0 }
    }

    #[test]
    fn variable_bytes_match_the_documented_examples() {
        // The "Unsigned variable byte" table of the internals document.
        for (bytes, v) in [
            (&[0x01][..], 1),
            (&[0x2A], 42),
            (&[0x7F], 127),
            (&[0x80, 0x01], 128),
            (&[0x81, 0x01], 129),
            (&[0xA0, 0xB7, 0x01], 23456),
        ] {
            assert_eq!(cur(bytes).uvb(), Ok(v));
        }
        // ZigZag: 0, -1, 1, -2 fold to 0, 1, 2, 3.
        for (u, s) in [(0u8, 0), (1, -1), (2, 1), (3, -2)] {
            assert_eq!(cur(&[u]).svb(), Ok(s));
        }
        assert_eq!(cur(&[0xFE, 0xFF, 0xFF, 0xFF, 0x0F]).svb(), Ok(i32::MAX));
        assert_eq!(cur(&[0x80; 5]).uvb(), Err(Stop::Bad));
        assert_eq!(cur(&[0x80]).uvb(), Err(Stop::Eof));
    }

    #[test]
    fn tag8_8svb_matches_the_documented_example() {
        // The document's example (0, 0, 4, 0, 8 -> 0b00010100, 0x04, 0x08) leaves out the
        // ZigZag step: with it, the bytes 0x04 and 0x08 are the values 2 and 4.
        let mut out = [0; 8];
        cur(&[0b0001_0100, 0x04, 0x08])
            .tag8_8svb(5, &mut out)
            .unwrap();
        assert_eq!(&out[..5], &[0, 0, 2, 0, 4]);
        assert_eq!(cur(&[0b0010_0000]).tag8_8svb(5, &mut out), Err(Stop::Bad));
        cur(&[0x03]).tag8_8svb(1, &mut out).unwrap();
        assert_eq!(out[0], -2);
    }

    #[test]
    fn tag8_4s16_matches_the_documented_example() {
        // 13, 0, 4, 2 with widths 8, 0, 4, 4 -> 0b01010010, 0x0D, 0x42.
        let mut out = [0; 8];
        let mut c = cur(&[0b0101_0010, 0x0D, 0x42]);
        c.tag8_4s16(&mut out).unwrap();
        assert_eq!(&out[..4], &[13, 0, 4, 2]);
        assert_eq!(c.pos, 3);
        // A 16-bit value after a nibble straddles bytes: tags 1 (4 bits) and 3 (16 bits).
        let mut c = cur(&[0b0000_1101, 0xF1, 0x23, 0x40]);
        c.tag8_4s16(&mut out).unwrap();
        assert_eq!(&out[..2], &[-1, 0x1234]);
    }

    #[test]
    fn tag2_3s32_all_widths() {
        let mut out = [0; 8];
        // 2 bits each: 01 10 11 -> 1, -2, -1.
        cur(&[0b0001_1011]).tag2_3s32(&mut out).unwrap();
        assert_eq!(&out[..3], &[1, -2, -1]);
        // 4 bits: 0x47 -> first 7; then 0x8F -> -8, -1.
        cur(&[0x47, 0x8F]).tag2_3s32(&mut out).unwrap();
        assert_eq!(&out[..3], &[7, -8, -1]);
        // 6 bits.
        cur(&[0b1010_0000, 0x1F, 0x3F]).tag2_3s32(&mut out).unwrap();
        assert_eq!(&out[..3], &[-32, 31, -1]);
        // Byte widths 1, 2, 4 (tags 0, 1, 3 -> 0b11_11_01_00).
        let b = [0xF4, 0xFF, 0x34, 0x12, 0x00, 0x00, 0x00, 0x80];
        let mut c = cur(&b);
        c.tag2_3s32(&mut out).unwrap();
        assert_eq!(&out[..3], &[-1, 0x1234, i32::MIN as i64]);
        assert_eq!(c.pos, 8);
    }

    #[test]
    fn neg_14bit_negates() {
        assert_eq!(cur(&[0x05]).neg_14bit(), Ok(-5));
        // 0x3FFF is -1 in 14 bits, so the value is 1.
        assert_eq!(cur(&[0xFF, 0x7F]).neg_14bit(), Ok(1));
    }
}
