//! Little-endian bit fields in a frame's data bytes (Intel byte order, as in
//! most CAN databases): bit `n` of the payload is bit `n % 8` of byte `n / 8`.

/// Write the low `width` bits of `value` at bit `offset` (`width` <= 32).
pub fn put(data: &mut [u8], offset: usize, width: usize, value: u32) {
    for i in 0..width {
        let bit = offset + i;
        let mask = 1u8 << (bit % 8);
        if value >> i & 1 == 1 {
            data[bit / 8] |= mask;
        } else {
            data[bit / 8] &= !mask;
        }
    }
}

/// Read `width` bits at bit `offset` as an unsigned value (`width` <= 32).
pub fn get(data: &[u8], offset: usize, width: usize) -> u32 {
    (0..width).fold(0u32, |acc, i| {
        let bit = offset + i;
        acc | (((data[bit / 8] >> (bit % 8)) & 1) as u32) << i
    })
}

/// Read `width` bits at `offset` as a two's-complement signed value.
pub fn get_signed(data: &[u8], offset: usize, width: usize) -> i32 {
    let raw = get(data, offset, width);
    let shift = 32 - width as u32;
    ((raw << shift) as i32) >> shift
}

/// Write a signed value as `width` two's-complement bits.
pub fn put_signed(data: &mut [u8], offset: usize, width: usize, value: i32) {
    put(data, offset, width, value as u32);
}

/// The range of a signed `width`-bit field.
pub fn signed_range(width: usize) -> (i32, i32) {
    let half = 1i64 << (width - 1);
    ((-half) as i32, (half - 1) as i32)
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    proptest! {
        #[test]
        fn signed_fields_round_trip(offset in 0usize..40, width in 2usize..=24, raw in any::<i32>()) {
            let (lo, hi) = signed_range(width);
            let v = raw.rem_euclid(hi - lo + 1) + lo;
            let mut data = [0xA5u8; 8];
            let before = data;
            put_signed(&mut data, offset, width, v);
            prop_assert_eq!(get_signed(&data, offset, width), v);
            // Bits outside the field are untouched.
            for bit in (0..64).filter(|b| *b < offset || *b >= offset + width) {
                prop_assert_eq!(get(&data, bit, 1), get(&before, bit, 1));
            }
        }
    }

    #[test]
    fn layout_is_little_endian() {
        let mut d = [0u8; 4];
        put(&mut d, 4, 12, 0xABC);
        assert_eq!(d, [0xC0, 0xAB, 0, 0]);
        assert_eq!(signed_range(21), (-(1 << 20), (1 << 20) - 1));
    }
}
