//! Property tests of the LPBUS codec: any frame round-trips through encode and the streaming
//! decoder, whatever the read split and whatever garbage surrounds it.

use proptest::prelude::*;
use torso_io::lpbus::{Decoder, Frame, FrameError, encode};

fn frame() -> impl Strategy<Value = Frame> {
    (
        any::<u16>(),
        any::<u16>(),
        prop::collection::vec(any::<u8>(), 0..300),
    )
        .prop_map(|(id, cmd, data)| Frame::new(id, cmd, data))
}

/// Garbage that cannot contain a start byte, so it can never look like a frame.
fn clean_garbage() -> impl Strategy<Value = Vec<u8>> {
    prop::collection::vec(
        any::<u8>().prop_filter("no start byte", |b| *b != 0x3A),
        0..40,
    )
}

/// Garbage rich in start bytes, terminators and small lengths, so false frames are tried
/// (and now and then one is even valid).
fn nasty_garbage() -> impl Strategy<Value = Vec<u8>> {
    let byte = prop_oneof![
        3 => Just(0x3Au8),
        2 => Just(0x00u8),
        1 => Just(0x01u8),
        1 => Just(0x0Du8),
        1 => Just(0x0Au8),
        2 => any::<u8>(),
    ];
    prop::collection::vec(byte, 0..40)
}

/// Pushes `bytes` in chunks whose sizes cycle through `splits`, draining after every push.
fn decode_split(bytes: &[u8], splits: &[usize]) -> (Vec<Result<Frame, FrameError>>, Decoder) {
    let mut dec = Decoder::new();
    let mut out = Vec::new();
    let mut rest = bytes;
    for &n in splits.iter().cycle() {
        if rest.is_empty() {
            break;
        }
        let (chunk, r) = rest.split_at(n.min(rest.len()));
        assert_eq!(dec.push(chunk), chunk.len());
        out.extend(dec.by_ref());
        rest = r;
    }
    (out, dec)
}

fn is_subsequence(needle: &[Frame], hay: &[Frame]) -> bool {
    let mut it = hay.iter();
    needle.iter().all(|n| it.any(|h| h == n))
}

proptest! {
    #[test]
    fn any_frame_round_trips(f in frame(), splits in prop::collection::vec(1usize..20, 1..8)) {
        let bytes = encode(&f).unwrap();
        prop_assert_eq!(bytes.len(), 11 + f.data.len());
        let (got, dec) = decode_split(&bytes, &splits);
        prop_assert_eq!(got, vec![Ok(f)]);
        prop_assert_eq!(dec.pending(), 0);
    }

    /// With garbage free of start bytes the output is exactly the frames, and exactly the
    /// garbage is counted as garbage.
    #[test]
    fn frames_between_clean_garbage_decode_exactly(
        parts in prop::collection::vec((clean_garbage(), frame()), 0..8),
        tail in clean_garbage(),
        splits in prop::collection::vec(1usize..64, 1..8),
    ) {
        let mut stream = Vec::new();
        let mut garbage = 0;
        for (g, f) in &parts {
            stream.extend_from_slice(g);
            garbage += g.len();
            stream.extend(encode(f).unwrap());
        }
        stream.extend_from_slice(&tail);
        garbage += tail.len();
        let (got, dec) = decode_split(&stream, &splits);
        let want: Vec<_> = parts.into_iter().map(|(_, f)| Ok(f)).collect();
        prop_assert_eq!(got.len(), want.len());
        prop_assert_eq!(got, want);
        let s = dec.stats();
        prop_assert_eq!(s.garbage_bytes, garbage as u64);
        prop_assert_eq!(s.bad_checksum + s.bad_terminator + s.oversize, 0);
    }

    /// With arbitrary garbage (false start bytes everywhere): every frame the decoder yields is
    /// a contiguous piece of the input and re-encodes to it; and unless garbage happened to form
    /// a valid frame of its own, every real frame comes out, in order. The stream ends with
    /// zeros, which no pending false frame can complete (zero bytes cannot form 0x0D 0x0A), so
    /// nothing is left waiting.
    #[test]
    fn frames_survive_garbage_with_false_starts(
        parts in prop::collection::vec((nasty_garbage(), frame()), 0..8),
        tail in nasty_garbage(),
        splits in prop::collection::vec(1usize..64, 1..8),
    ) {
        let mut stream = Vec::new();
        for (g, f) in &parts {
            stream.extend_from_slice(g);
            stream.extend(encode(f).unwrap());
        }
        stream.extend_from_slice(&tail);
        stream.extend(std::iter::repeat_n(0u8, 11 + 1024));
        let (got, dec) = decode_split(&stream, &splits);
        let frames: Vec<Frame> = got.into_iter().filter_map(Result::ok).collect();
        for f in &frames {
            let bytes = encode(f).unwrap();
            prop_assert!(stream.windows(bytes.len()).any(|w| w == bytes.as_slice()));
        }
        prop_assert_eq!(dec.stats().frames, frames.len() as u64);
        let real: Vec<Frame> = parts.into_iter().map(|(_, f)| f).collect();
        if frames.iter().all(|f| real.contains(f)) {
            prop_assert!(is_subsequence(&real, &frames), "real {:?}\ngot {:?}", real, frames);
        }
        // Only a partial header of zeros (no start byte) can remain.
        prop_assert_eq!(dec.pending(), 0);
    }

    /// Arbitrary bytes never panic, and whatever comes out is a valid frame of the input.
    #[test]
    fn arbitrary_bytes_never_panic(
        bytes in prop::collection::vec(any::<u8>(), 0..2000),
        splits in prop::collection::vec(1usize..200, 1..8),
    ) {
        let (got, _) = decode_split(&bytes, &splits);
        for f in got.into_iter().filter_map(Result::ok) {
            let enc = encode(&f).unwrap();
            prop_assert!(bytes.windows(enc.len()).any(|w| w == enc.as_slice()));
        }
    }
}
