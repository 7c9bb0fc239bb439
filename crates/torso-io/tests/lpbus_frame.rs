//! LPBUS frames: exact bytes computed by hand from the format, and the decoder's handling of
//! split input, garbage, bad LRC, bad terminator and oversize lengths.

use torso_io::lpbus::{Decoder, DecoderStats, EncodeError, Frame, FrameError, encode, lrc};

/// Decodes `bytes` pushed in chunks of `chunk`, draining after every push.
fn decode_chunked(dec: &mut Decoder, bytes: &[u8], chunk: usize) -> Vec<Result<Frame, FrameError>> {
    let mut out = Vec::new();
    for c in bytes.chunks(chunk) {
        assert_eq!(
            dec.push(c),
            c.len(),
            "push must take a small chunk after a drain"
        );
        out.extend(dec.by_ref());
    }
    out
}

// GOTO_STREAM_MODE (7) to sensor 1, no data: LRC = 0x01 + 0x07 = 0x08.
const STREAM_MODE: [u8; 11] = [
    0x3A, 0x01, 0x00, 0x07, 0x00, 0x00, 0x00, 0x08, 0x00, 0x0D, 0x0A,
];
// SET_STREAM_FREQ (11) 100 Hz to sensor 1: LRC = 0x01 + 0x0B + 0x04 + 0x64 = 0x74.
const FREQ_100: [u8; 15] = [
    0x3A, 0x01, 0x00, 0x0B, 0x00, 0x04, 0x00, 0x64, 0x00, 0x00, 0x00, 0x74, 0x00, 0x0D, 0x0A,
];

#[test]
fn hand_computed_frames_encode_exactly() {
    assert_eq!(encode(&Frame::empty(1, 7)).unwrap(), STREAM_MODE);
    assert_eq!(
        encode(&Frame::new(1, 11, vec![0x64, 0, 0, 0])).unwrap(),
        FREQ_100
    );
    // Multi-byte fields are little-endian and the LRC carries past 0xFF:
    // 0x01 + 0x02 + 0x03 + 0x04 + 0x03 + 0x00 + 3 * 0xFF = 778 = 0x030A.
    let f = Frame::new(0x0201, 0x0403, vec![0xFF, 0xFF, 0xFF]);
    assert_eq!(
        encode(&f).unwrap(),
        [
            0x3A, 0x01, 0x02, 0x03, 0x04, 0x03, 0x00, 0xFF, 0xFF, 0xFF, 0x0A, 0x03, 0x0D, 0x0A
        ]
    );
    assert_eq!(lrc(0x0201, 0x0403, 3, &[0xFF; 3]), 0x030A);
}

#[test]
fn lrc_wraps_at_16_bits() {
    // id 0xFFFF: 0xFF + 0xFF; command 0: 0; length 258 = 0x0102: 0x02 + 0x01; 258 data bytes
    // of 0xFF: 65790. Sum = 510 + 3 + 65790 = 66303 = 0x1_02FF, which wraps to 0x02FF.
    let data = vec![0xFF; 258];
    assert_eq!(lrc(0xFFFF, 0, 258, &data), 0x02FF);
}

#[test]
fn oversize_data_is_an_encode_error_not_a_panic() {
    let f = Frame::new(1, 9, vec![0; 65536]);
    assert_eq!(encode(&f), Err(EncodeError::DataTooLong { len: 65536 }));
    assert_eq!(
        encode(&Frame::new(1, 9, vec![0; 65535])).unwrap().len(),
        65546
    );
}

#[test]
fn decodes_hand_computed_bytes_split_at_every_byte() {
    let mut stream = STREAM_MODE.to_vec();
    stream.extend_from_slice(&FREQ_100);
    let mut dec = Decoder::new();
    let got = decode_chunked(&mut dec, &stream, 1);
    assert_eq!(
        got,
        vec![
            Ok(Frame::empty(1, 7)),
            Ok(Frame::new(1, 11, vec![0x64, 0, 0, 0]))
        ]
    );
    assert_eq!(
        dec.stats(),
        DecoderStats {
            frames: 2,
            ..DecoderStats::default()
        }
    );
    assert_eq!(dec.pending(), 0);
}

#[test]
fn corrupt_lrc_is_rejected_and_the_next_frame_still_decodes() {
    let mut bad = FREQ_100;
    bad[11] = 0x75; // LRC low byte off by one
    let mut stream = bad.to_vec();
    stream.extend_from_slice(&STREAM_MODE);
    let mut dec = Decoder::new();
    let got = decode_chunked(&mut dec, &stream, 4);
    assert_eq!(
        got,
        vec![
            Err(FrameError::BadChecksum {
                computed: 0x0074,
                received: 0x0075
            }),
            Ok(Frame::empty(1, 7)),
        ]
    );
    let s = dec.stats();
    assert_eq!((s.frames, s.bad_checksum), (1, 1));
    // The rejected frame's 15 bytes are skipped as garbage (its start byte, then the rest
    // while looking for the next start byte).
    assert_eq!(s.garbage_bytes, 15);
}

#[test]
fn corrupt_data_byte_fails_the_lrc() {
    let mut bad = FREQ_100;
    bad[7] = 0x65; // 101 Hz: the data no longer sums to the LRC
    let mut dec = Decoder::new();
    let got = decode_chunked(&mut dec, &bad, 64);
    assert_eq!(
        got,
        vec![Err(FrameError::BadChecksum {
            computed: 0x0075,
            received: 0x0074
        })]
    );
}

#[test]
fn bad_terminator_is_rejected() {
    let mut bad = STREAM_MODE;
    bad[10] = 0x0B;
    let mut stream = bad.to_vec();
    stream.extend_from_slice(&FREQ_100);
    let mut dec = Decoder::new();
    let got = decode_chunked(&mut dec, &stream, 3);
    assert_eq!(
        got,
        vec![
            Err(FrameError::BadTerminator {
                found: [0x0D, 0x0B]
            }),
            Ok(Frame::new(1, 11, vec![0x64, 0, 0, 0])),
        ]
    );
    assert_eq!(dec.stats().bad_terminator, 1);
}

#[test]
fn garbage_before_between_and_after_frames_is_skipped_and_counted() {
    let mut stream = vec![0x00, 0xFF, 0x0D, 0x0A];
    stream.extend_from_slice(&STREAM_MODE);
    stream.extend_from_slice(&[0x55; 5]);
    stream.extend_from_slice(&FREQ_100);
    stream.extend_from_slice(&[0x01, 0x02]);
    let mut dec = Decoder::new();
    let got = decode_chunked(&mut dec, &stream, 5);
    assert_eq!(got.len(), 2);
    assert!(got.iter().all(Result::is_ok));
    assert_eq!(dec.stats().garbage_bytes, 4 + 5 + 2);
}

#[test]
fn false_start_byte_inside_garbage_does_not_hide_the_real_frame() {
    // A start byte whose "length" (0x0003) is plausible: the decoder waits for 14 bytes, finds a
    // bad LRC and resumes right after that start byte, where the real frame begins.
    let mut stream = vec![0x3A, 0x00, 0x00, 0x00, 0x00, 0x03, 0x00];
    stream.extend_from_slice(&STREAM_MODE);
    stream.extend_from_slice(&STREAM_MODE);
    let mut dec = Decoder::new();
    let got = decode_chunked(&mut dec, &stream, 2);
    let frames: Vec<_> = got.iter().filter_map(|r| r.as_ref().ok()).collect();
    assert_eq!(frames, vec![&Frame::empty(1, 7), &Frame::empty(1, 7)]);
    assert_eq!(dec.stats().bad_checksum, 1);
}

#[test]
fn length_beyond_the_maximum_is_garbage() {
    // Length 0x0401 = 1025 > 1024.
    let mut stream = vec![0x3A, 0x01, 0x00, 0x09, 0x00, 0x01, 0x04];
    stream.extend_from_slice(&STREAM_MODE);
    let mut dec = Decoder::new();
    let got = decode_chunked(&mut dec, &stream, 7);
    assert_eq!(
        got,
        vec![
            Err(FrameError::Oversize {
                len: 1025,
                max: 1024
            }),
            Ok(Frame::empty(1, 7)),
        ]
    );
    // A smaller maximum rejects what the default accepts.
    let mut dec = Decoder::with_max_data_len(3);
    let got = decode_chunked(&mut dec, &FREQ_100, 15);
    assert_eq!(got, vec![Err(FrameError::Oversize { len: 4, max: 3 })]);
}

#[test]
fn full_u16_length_is_read() {
    // Length 0x0100 = 256: a decoder that truncated the length to a byte would see 0.
    let data: Vec<u8> = (0..=255).collect();
    let f = Frame::new(1, 9, data);
    let bytes = encode(&f).unwrap();
    assert_eq!(&bytes[5..7], &[0x00, 0x01]);
    let mut dec = Decoder::new();
    assert_eq!(decode_chunked(&mut dec, &bytes, 100), vec![Ok(f)]);
}

#[test]
fn memory_is_bounded_and_push_says_what_it_took() {
    let mut dec = Decoder::new();
    let cap = dec.capacity();
    assert_eq!(cap, 2 * (11 + 1024));
    // Never drained: a flood of frames fills the buffer, then push takes nothing more.
    let frame = encode(&Frame::empty(1, 7)).unwrap();
    let flood: Vec<u8> = frame.iter().copied().cycle().take(3 * cap).collect();
    let taken = dec.push(&flood);
    assert_eq!(taken, cap);
    assert_eq!(dec.push(&flood[taken..]), 0);
    assert_eq!(dec.pending(), cap);
    // feed() takes everything, draining as it goes.
    let mut n = 0;
    dec.feed(&flood[taken..], |r| {
        assert!(r.is_ok());
        n += 1;
    });
    assert_eq!(n, 3 * cap / 11);
    assert_eq!(dec.pending(), 3 * cap % 11);
}

#[test]
fn garbage_alone_never_accumulates() {
    let mut dec = Decoder::new();
    for _ in 0..100 {
        assert_eq!(dec.push(&[0x00; 1000]), 1000);
        assert!(dec.next().is_none());
        assert_eq!(dec.pending(), 0);
    }
    assert_eq!(dec.stats().garbage_bytes, 100_000);
}
