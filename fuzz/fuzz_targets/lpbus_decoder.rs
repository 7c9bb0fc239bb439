//! Fuzzes the LPBUS stream decoder: the first 8 bytes choose the read splits, the rest is the
//! byte stream, pushed chunk by chunk into two decoders (default and small maximum length).
//! Invariants: nothing panics; push takes every chunk of at most half
//! the capacity after a drain; every frame yielded
//! re-encodes to bytes that decode to the same frame; and its payload, read as sensor data with
//! a few output bitsets, either has the wrong length or decodes and re-encodes consistently.
#![no_main]

use libfuzzer_sys::fuzz_target;
use torso_io::lpbus::data::payload_len;
use torso_io::lpbus::outputs::bits;
use torso_io::lpbus::{Decoder, Frame, Outputs, decode_sensor_data, encode, encode_sensor_data};

fn bitsets(frame: &Frame) -> [Outputs; 5] {
    let lp = |o: Outputs| Outputs {
        low_precision: true,
        ..o
    };
    let from_data = frame
        .data
        .get(..4)
        .map_or(0, |b| u32::from_le_bytes([b[0], b[1], b[2], b[3]]));
    [
        Outputs::QUATERNION_GYRO,
        lp(Outputs::QUATERNION_GYRO),
        Outputs::from_bits(bits::ALL & !bits::LOW_PRECISION),
        Outputs::from_bits(bits::ALL),
        Outputs::from_bits(from_data),
    ]
}

fn check_payload(data: &[u8], o: Outputs) {
    let Ok(d) = decode_sensor_data(data, o) else {
        assert_ne!(data.len(), payload_len(o));
        return;
    };
    assert_eq!(data.len(), payload_len(o));
    let re = encode_sensor_data(&d, o).expect("decoded sensor data re-encodes");
    let again = decode_sensor_data(&re, o).expect("re-encoded sensor data decodes");
    // Debug output compares NaN with NaN as equal.
    let shown = format!("{d:?}");
    assert_eq!(shown, format!("{again:?}"));
    if o.low_precision || !shown.contains("NaN") {
        assert_eq!(re, data);
    }
}

fn check_frame(frame: &Frame) {
    let bytes = encode(frame).expect("a decoded frame is encodable");
    let mut dec = Decoder::new();
    let mut out = Vec::new();
    dec.feed(&bytes, |r| out.push(r));
    assert_eq!(out, vec![Ok(frame.clone())]);
    for o in bitsets(frame) {
        check_payload(&frame.data, o);
    }
}

fuzz_target!(|input: &[u8]| {
    let (splits, stream) = input.split_at(input.len().min(8));
    let splits: Vec<usize> = if splits.is_empty() {
        vec![1]
    } else {
        splits.iter().map(|&b| 1 + usize::from(b % 64)).collect()
    };
    for mut dec in [Decoder::new(), Decoder::with_max_data_len(40)] {
        let max = usize::from(dec.max_data_len());
        let mut rest = stream;
        let mut sizes = splits.iter().cycle();
        while !rest.is_empty() {
            let n = sizes.next().copied().unwrap_or(1).min(rest.len());
            let chunk = &rest[..n];
            let taken = dec.push(chunk);
            if chunk.len() <= dec.capacity() / 2 {
                assert_eq!(taken, chunk.len());
            }
            for frame in dec.by_ref().flatten() {
                assert!(frame.data.len() <= max);
                check_frame(&frame);
            }
            rest = &rest[taken..];
        }
        assert!(dec.pending() <= dec.capacity());
    }
});
