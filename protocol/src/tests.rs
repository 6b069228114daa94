//! Round trips, frame sizes, resynchronization, and damage that must never pass for a frame.

use std::vec::Vec;

use super::*;

/// Every message, with values at the ends of their ranges.
fn every_message() -> Vec<Message> {
    let joints = [-3.49, 1.57, -2.09, 2.61, -2.61, f64::MAX];
    Vec::from([
        Message::Hello { version: VERSION },
        Message::Enable { on: true },
        Message::Stream {
            period_us: u32::MAX,
            prefill: u16::MAX,
        },
        Message::Setpoint(Setpoint {
            index: u32::MAX,
            joints,
            suction: true,
            last: true,
        }),
        Message::Stop,
        Message::Heartbeat,
        Message::QueryWorld,
        Message::Welcome(Welcome {
            version: u16::MAX,
            dof: 6,
            queue: u16::MAX,
            watchdog_ms: u16::MAX,
            min_period_us: u32::MAX,
            max_period_us: u32::MAX,
            simulated: true,
        }),
        Message::Feedback(Feedback {
            time_us: u64::MAX,
            applied: Some(u32::MAX),
            joints,
            suction: true,
            state: State::Faulted,
            fault: Some(FaultKind::Unsupported),
            queue: u16::MAX,
        }),
        Message::Fault(Fault {
            kind: FaultKind::Collision,
            index: Some(u32::MAX),
            joint: Some(5),
            value: -0.0,
            limit: f64::INFINITY,
            detail: text(&"é".repeat(MAX_TEXT)),
        }),
        Message::World { count: u16::MAX },
        Message::Block(Block {
            index: u16::MAX,
            name: text(&"b".repeat(MAX_TEXT)),
            position: [1e6, -1e6, 0.5],
            yaw: -3.0,
            size: [30.0, 30.0, 1e3],
            held: true,
        }),
    ])
}

fn encoded(seq: u16, message: &Message) -> Vec<u8> {
    let mut buf = [0u8; MAX_FRAME];
    let frame = Frame {
        seq,
        message: message.clone(),
    };
    encode(&frame, &mut buf).expect("fits").to_vec()
}

fn decoded(bytes: &[u8]) -> Vec<Result<Frame, FrameError>> {
    let mut decoder = Decoder::new();
    bytes.iter().filter_map(|&b| decoder.push(b)).collect()
}

#[test]
fn every_message_survives_the_wire_and_fits_a_frame() {
    for message in every_message() {
        let bytes = encoded(u16::MAX, &message);
        assert!(
            bytes.len() <= MAX_FRAME,
            "{message:?}: {} bytes",
            bytes.len()
        );
        assert_eq!(bytes.last(), Some(&0));
        assert!(!bytes[..bytes.len() - 1].contains(&0), "a zero inside");
        let frames = decoded(&bytes);
        assert_eq!(
            frames,
            Vec::from([Ok(Frame {
                seq: u16::MAX,
                message
            })])
        );
    }
}

#[test]
fn frame_sizes_are_the_ones_documented() {
    // docs/protocol.md: a setpoint takes at most 65 bytes on the wire, feedback 81; the
    // highest control rates follow from these.
    let size = |m: &Message| encoded(u16::MAX, m).len();
    let all = every_message();
    assert_eq!(size(&all[3]), 65, "setpoint");
    assert_eq!(size(&all[8]), 81, "feedback");
    // A typical setpoint early in a stream is smaller only by its varints.
    let early = Message::Setpoint(Setpoint {
        index: 5,
        joints: [0.1; DOF],
        suction: false,
        last: false,
    });
    assert_eq!(encoded(5, &early).len(), 59);
    // The largest message of all fits with room to spare.
    assert!(all.iter().map(size).max().unwrap_or(0) < MAX_FRAME);
}

#[test]
fn text_is_cut_at_a_character_boundary() {
    assert_eq!(text("pond").as_str(), "pond");
    let long = text(&"é".repeat(40));
    assert_eq!(long.len(), MAX_TEXT);
    // 64 = 21 * 3 + 1: a 3-byte character does not fit in the last byte.
    assert_eq!(text(&"€".repeat(30)).len(), MAX_TEXT - 1);
}

#[test]
fn frames_are_found_again_after_garbage() {
    let mut state = 0x1234_5678_u32;
    let mut noise = |n: usize| -> Vec<u8> {
        (0..n)
            .map(|_| {
                state ^= state << 13;
                state ^= state >> 17;
                state ^= state << 5;
                state as u8
            })
            .collect()
    };
    let messages = every_message();
    let mut wire = Vec::new();
    for (k, m) in messages.iter().enumerate() {
        // Garbage before each frame, ending in a zero so the garbage is a frame of its own
        // (a receiver that joins mid-frame sees exactly this), and sometimes without.
        wire.extend(noise(3 + 37 * k));
        if k % 2 == 0 {
            wire.push(0);
        }
        wire.extend(encoded(k as u16, m));
    }
    let good: Vec<Frame> = decoded(&wire).into_iter().filter_map(Result::ok).collect();
    // Every frame preceded by a zero comes through; one whose garbage runs into it is lost
    // (and a receiver would see the gap in the sequence numbers).
    let expected: Vec<u16> = (0..messages.len() as u16).step_by(2).collect();
    let seqs: Vec<u16> = good.iter().map(|f| f.seq).collect();
    for seq in &expected {
        assert!(seqs.contains(seq), "frame {seq} lost: got {seqs:?}");
    }
    for f in &good {
        assert_eq!(f.message, messages[usize::from(f.seq)]);
    }
    // Too long a run without a zero is discarded, and the next frame decodes.
    let mut wire = std::vec![7u8; 3 * MAX_FRAME];
    wire.push(0);
    wire.extend(encoded(9, &Message::Stop));
    let frames = decoded(&wire);
    assert_eq!(frames[0], Err(FrameError::TooLong));
    assert_eq!(
        frames[1],
        Ok(Frame {
            seq: 9,
            message: Message::Stop
        })
    );
}

#[test]
fn no_damaged_byte_ever_passes_for_a_frame() {
    // Every byte of a setpoint frame changed to every other value: the CRC (or the COBS
    // structure) rejects each, and nothing else is ever taken for a frame.
    let message = every_message().swap_remove(3);
    let clean = encoded(41, &message);
    let mut damaged_frames = 0;
    for position in 0..clean.len() - 1 {
        for flip in 1..=255u8 {
            let mut wire = clean.clone();
            wire[position] ^= flip;
            for result in decoded(&wire) {
                assert!(
                    result.is_err(),
                    "byte {position} xor {flip:#04x} decoded as {result:?}"
                );
                damaged_frames += 1;
            }
        }
    }
    assert!(damaged_frames > 255 * (clean.len() - 1) / 2);
}

#[test]
fn the_sequence_tells_a_lost_frame_from_the_next_one() {
    let mut seq = Sequence::new();
    assert_eq!(seq.check(65_534), Ok(()));
    assert_eq!(seq.check(65_535), Ok(()));
    assert_eq!(seq.check(0), Ok(()), "wraps");
    assert_eq!(seq.check(3), Err(2), "frames 1 and 2 lost");
    assert_eq!(seq.check(4), Ok(()), "follows on after a gap");
    seq.reset();
    assert_eq!(seq.check(100), Ok(()));
    let mut encoder = Encoder::new();
    let mut buf = [0u8; MAX_FRAME];
    for expected in 0..3u16 {
        let bytes = encoder.encode(&Message::Heartbeat, &mut buf).expect("fits");
        let frame = decoded(bytes).pop().and_then(Result::ok).expect("a frame");
        assert_eq!(frame.seq, expected);
    }
    assert_eq!(encoder.next_seq(), 3);
    assert_eq!(encoder.encode(&Message::Stop, &mut [0u8; 4]), Err(Overflow));
    assert_eq!(
        encoder.next_seq(),
        3,
        "a frame that does not fit is not counted"
    );
}

#[test]
fn the_example_frames_of_the_specification_are_these_bytes() {
    // docs/protocol.md, "Examples": a heartbeat, a hello, a setpoint, byte for byte.
    assert_eq!(
        encoded(0, &Message::Heartbeat),
        [0x01, 0x06, 0x05, 0xce, 0x63, 0x90, 0xc4, 0x00]
    );
    assert_eq!(
        encoded(0, &Message::Hello { version: 1 }),
        [0x01, 0x01, 0x06, 0x01, 0x79, 0x20, 0x0f, 0x92, 0x00]
    );
    let setpoint = Message::Setpoint(Setpoint {
        index: 2,
        joints: [0.0, 0.5, 0.0, 0.0, 0.0, 0.0],
        suction: true,
        last: false,
    });
    let hex = "04 07 03 02 01 01 01 01 01 01 01 01 01 01 01 01 01 03 e0 3f 01 01 01 01 01 01 01 01 \
               01 01 01 01 01 01 01 01 01 01 01 01 01 01 01 01 01 01 01 01 01 01 01 02 01 05 52 \
               8f 61 ec 00";
    let expected: Vec<u8> = (hex.split_whitespace())
        .map(|b| u8::from_str_radix(b, 16).expect("hex"))
        .collect();
    assert_eq!(encoded(7, &setpoint), expected);
    assert_eq!(expected.len(), 59);
    // The CRC is CRC-32C: its check value over "123456789".
    assert_eq!(CRC.checksum(b"123456789"), 0xe306_9283);
}

#[test]
fn a_frame_is_exactly_its_body_and_crc_and_at_most_max_frame_bytes() {
    // A heartbeat's body and its CRC is a frame; with three bytes more it is not.
    let body = [0x00u8, 0x05];
    let mut raw = body.to_vec();
    raw.extend(CRC.checksum(&body).to_le_bytes());
    let mut wire = std::vec![0u8; MAX_FRAME];
    let n = cobs::encode(&raw, &mut wire);
    let mut good = wire[..n].to_vec();
    assert_eq!(decode(&mut good).map(|f| f.message), Ok(Message::Heartbeat));
    raw.extend([9, 9, 9]);
    let n = cobs::encode(&raw, &mut wire);
    assert_eq!(decode(&mut wire[..n].to_vec()), Err(FrameError::Damaged));
    // MAX_FRAME bytes with the delimiter pass the length check (and are then judged on their
    // content); one more is too long.
    let run = |len: usize| {
        let mut d = Decoder::new();
        for _ in 0..len - 1 {
            assert_eq!(d.push(7), None);
        }
        d.push(0)
    };
    assert_eq!(run(MAX_FRAME), Some(Err(FrameError::Damaged)));
    assert_eq!(run(MAX_FRAME + 1), Some(Err(FrameError::TooLong)));
}
