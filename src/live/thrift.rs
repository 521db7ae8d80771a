//! Greta's Thrift link (issue #15): the messages Greta's `FAPSender` / `BAPSender` send to a
//! player (isir/greta `tools/ThriftGreta/ThriftGreta.thrift`: service `SimpleCom` with
//! `bool isStarted()` and `void send(1: Message m)`), read from Thrift's binary protocol by hand.
//!
//! ```text
//! struct ThriftAnimParam      { 1: bool mask, 2: i32 value }
//! struct ThriftAnimParamFrame { 1: list<ThriftAnimParam> animParamList, 2: i32 frameNumber }
//! struct Message { 1: string type, 2: string id, 3: i64 time,
//!                  4: optional list<ThriftAnimParamFrame> APFrameList, 5..9: optional … }
//! ```
//!
//! `Message.type` is `"FAPFrames"` or `"BAPFrames"`; a frame's list is indexed by the
//! parameter's ordinal in Greta's `FAPType` / `BAPType`, where 0 is no parameter and `i` is FAP
//! or BAP `i`. Calls come as strict binary messages (`0x8001` version, name, sequence id),
//! unframed or in 4-byte length frames (both are read). Every length is checked against what is
//! left of the message, and nesting is bounded, so no input can make the reader allocate or
//! recurse without bound.

/// Thrift's field and element types (binary protocol).
const T_STOP: u8 = 0;
const T_BOOL: u8 = 2;
const T_BYTE: u8 = 3;
const T_DOUBLE: u8 = 4;
const T_I16: u8 = 6;
const T_I32: u8 = 8;
const T_I64: u8 = 10;
const T_STRING: u8 = 11;
const T_STRUCT: u8 = 12;
const T_MAP: u8 = 13;
const T_SET: u8 = 14;
const T_LIST: u8 = 15;

/// Message types.
pub const CALL: u8 = 1;
pub const REPLY: u8 = 2;
pub const EXCEPTION: u8 = 3;
pub const ONEWAY: u8 = 4;

/// The strict binary protocol's version word (`VERSION_1`).
const VERSION_1: u32 = 0x8001_0000;

/// How deep structs, lists, sets and maps may nest in a skipped value.
const MAX_DEPTH: usize = 16;

/// What a Thrift message could not be read as.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum ThriftError {
    /// The message ends before a value it announces.
    #[error("the message ends at byte {at}, inside a value")]
    Truncated { at: usize },
    /// A value the protocol does not allow.
    #[error("byte {at}: {what}")]
    Bad { at: usize, what: String },
}

/// One animation parameter frame: its number and, per parameter (FAP or BAP number), the value
/// when its mask is on.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct ParamFrame {
    /// `frameNumber`.
    pub number: i32,
    /// `(parameter number, value)` for every entry whose mask is on, in order.
    pub set: Vec<(usize, i32)>,
    /// Entries in the frame's list (the parameter ordinals it covers, 0 included).
    pub entries: usize,
}

/// A `Message` (only what a player needs of it).
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Message {
    /// `"FAPFrames"` or `"BAPFrames"`.
    pub kind: String,
    /// The request's id.
    pub id: String,
    /// The sender's clock (ms).
    pub time: i64,
    /// The frames.
    pub frames: Vec<ParamFrame>,
}

/// A call read off the wire.
#[derive(Debug, Clone, PartialEq)]
pub struct Call {
    /// The method: `send`, `isStarted`, or whatever else the client asks.
    pub name: String,
    /// `CALL` or `ONEWAY`.
    pub kind: u8,
    /// The sequence id the reply must carry.
    pub seq: i32,
    /// For `send`, its message.
    pub message: Option<Message>,
    /// Bytes the call took.
    pub len: usize,
}

/// A reader over one message's bytes.
struct Reader<'a> {
    bytes: &'a [u8],
    at: usize,
}

impl<'a> Reader<'a> {
    fn take(&mut self, n: usize) -> Result<&'a [u8], ThriftError> {
        if self.bytes.len() - self.at < n {
            return Err(ThriftError::Truncated {
                at: self.bytes.len(),
            });
        }
        let s = &self.bytes[self.at..self.at + n];
        self.at += n;
        Ok(s)
    }
    fn u8(&mut self) -> Result<u8, ThriftError> {
        Ok(self.take(1)?[0])
    }
    fn i16(&mut self) -> Result<i16, ThriftError> {
        Ok(i16::from_be_bytes(
            self.take(2)?.try_into().expect("2 bytes"),
        ))
    }
    fn i32(&mut self) -> Result<i32, ThriftError> {
        Ok(i32::from_be_bytes(
            self.take(4)?.try_into().expect("4 bytes"),
        ))
    }
    fn i64(&mut self) -> Result<i64, ThriftError> {
        Ok(i64::from_be_bytes(
            self.take(8)?.try_into().expect("8 bytes"),
        ))
    }
    fn bad(&self, what: impl Into<String>) -> ThriftError {
        ThriftError::Bad {
            at: self.at,
            what: what.into(),
        }
    }
    /// A length, which must fit in what is left (at `unit` bytes at least per element).
    fn len(&mut self, unit: usize) -> Result<usize, ThriftError> {
        let n = self.i32()?;
        let n = usize::try_from(n).map_err(|_| self.bad(format!("negative length {n}")))?;
        if n.saturating_mul(unit.max(1)) > self.bytes.len() - self.at {
            return Err(ThriftError::Truncated {
                at: self.bytes.len(),
            });
        }
        Ok(n)
    }
    fn string(&mut self) -> Result<String, ThriftError> {
        let n = self.len(1)?;
        Ok(String::from_utf8_lossy(self.take(n)?).into_owned())
    }
    /// The smallest encoding of a value of type `t` (so that a list's length can be checked
    /// against the bytes left).
    fn min_size(&self, t: u8) -> Result<usize, ThriftError> {
        Ok(match t {
            T_BOOL | T_BYTE | T_STRUCT => 1,
            T_I16 => 2,
            T_I32 | T_STRING => 4,
            T_DOUBLE | T_I64 => 8,
            T_LIST | T_SET => 5,
            T_MAP => 6,
            other => return Err(self.bad(format!("unknown type {other}"))),
        })
    }
    /// A list's or set's element type and length.
    fn list_header(&mut self) -> Result<(u8, usize), ThriftError> {
        let t = self.u8()?;
        let unit = self.min_size(t)?;
        Ok((t, self.len(unit)?))
    }
    /// Skips a value of type `t`.
    fn skip(&mut self, t: u8, depth: usize) -> Result<(), ThriftError> {
        if depth > MAX_DEPTH {
            return Err(self.bad("values nested too deep"));
        }
        match t {
            T_BOOL | T_BYTE => {
                self.take(1)?;
            }
            T_I16 => {
                self.take(2)?;
            }
            T_I32 => {
                self.take(4)?;
            }
            T_DOUBLE | T_I64 => {
                self.take(8)?;
            }
            T_STRING => {
                let n = self.len(1)?;
                self.take(n)?;
            }
            T_STRUCT => loop {
                let ft = self.u8()?;
                if ft == T_STOP {
                    break;
                }
                self.i16()?;
                self.skip(ft, depth + 1)?;
            },
            T_LIST | T_SET => {
                let (et, n) = self.list_header()?;
                for _ in 0..n {
                    self.skip(et, depth + 1)?;
                }
            }
            T_MAP => {
                let (kt, vt) = (self.u8()?, self.u8()?);
                let unit = self.min_size(kt)? + self.min_size(vt)?;
                let n = self.len(unit)?;
                for _ in 0..n {
                    self.skip(kt, depth + 1)?;
                    self.skip(vt, depth + 1)?;
                }
            }
            other => return Err(self.bad(format!("unknown type {other}"))),
        }
        Ok(())
    }
    /// The fields of a struct: `f(reader, field id, type)` reads those it knows (returning
    /// false for the others, which are skipped).
    fn fields(
        &mut self,
        mut f: impl FnMut(&mut Self, i16, u8) -> Result<bool, ThriftError>,
    ) -> Result<(), ThriftError> {
        loop {
            let t = self.u8()?;
            if t == T_STOP {
                return Ok(());
            }
            let id = self.i16()?;
            if !f(self, id, t)? {
                self.skip(t, 1)?;
            }
        }
    }
}

/// Reads one call: the message header and, for `send`, its `Message`.
pub fn read_call(bytes: &[u8]) -> Result<Call, ThriftError> {
    let mut r = Reader { bytes, at: 0 };
    let word = r.i32()? as u32;
    if word & 0xffff_0000 != VERSION_1 {
        return Err(ThriftError::Bad {
            at: 0,
            what: format!(
                "not a strict binary-protocol message (version word {word:#010x}); Greta's \
                 sender uses TBinaryProtocol"
            ),
        });
    }
    let kind = (word & 0xff) as u8;
    if kind != CALL && kind != ONEWAY {
        return Err(r.bad(format!("message type {kind}: expected a call")));
    }
    let name = r.string()?;
    let seq = r.i32()?;
    let mut message = None;
    r.fields(|r, id, t| {
        if name == "send" && id == 1 && t == T_STRUCT {
            message = Some(read_message(r)?);
            return Ok(true);
        }
        Ok(false)
    })?;
    if name == "send" && message.is_none() {
        return Err(r.bad("`send` without its message (field 1)"));
    }
    Ok(Call {
        name,
        kind,
        seq,
        message,
        len: r.at,
    })
}

fn read_message(r: &mut Reader<'_>) -> Result<Message, ThriftError> {
    let mut m = Message::default();
    r.fields(|r, id, t| {
        Ok(match (id, t) {
            (1, T_STRING) => {
                m.kind = r.string()?;
                true
            }
            (2, T_STRING) => {
                m.id = r.string()?;
                true
            }
            (3, T_I64) => {
                m.time = r.i64()?;
                true
            }
            (4, T_LIST) => {
                let (et, n) = r.list_header()?;
                if et != T_STRUCT {
                    return Err(r.bad("APFrameList holds no structs"));
                }
                m.frames.reserve(n);
                for _ in 0..n {
                    m.frames.push(read_frame(r)?);
                }
                true
            }
            _ => false,
        })
    })?;
    Ok(m)
}

fn read_frame(r: &mut Reader<'_>) -> Result<ParamFrame, ThriftError> {
    let mut f = ParamFrame::default();
    r.fields(|r, id, t| {
        Ok(match (id, t) {
            (1, T_LIST) => {
                let (et, n) = r.list_header()?;
                if et != T_STRUCT {
                    return Err(r.bad("animParamList holds no structs"));
                }
                f.entries = n;
                for i in 0..n {
                    let (mut mask, mut value) = (false, 0);
                    r.fields(|r, id, t| {
                        Ok(match (id, t) {
                            (1, T_BOOL) => {
                                mask = r.u8()? != 0;
                                true
                            }
                            (2, T_I32) => {
                                value = r.i32()?;
                                true
                            }
                            _ => false,
                        })
                    })?;
                    if mask && i > 0 {
                        f.set.push((i, value));
                    }
                }
                true
            }
            (2, T_I32) => {
                f.number = r.i32()?;
                true
            }
            _ => false,
        })
    })?;
    Ok(f)
}

/// The reply to `call` (none for a one-way call): `isStarted` answers true, `send` returns,
/// anything else gets Thrift's "unknown method" exception.
pub fn reply(call: &Call) -> Option<Vec<u8>> {
    if call.kind == ONEWAY {
        return None;
    }
    let mut out = Vec::new();
    let known = call.name == "send" || call.name == "isStarted";
    let kind = if known { REPLY } else { EXCEPTION };
    out.extend_from_slice(&(VERSION_1 | u32::from(kind)).to_be_bytes());
    out.extend_from_slice(&(call.name.len() as i32).to_be_bytes());
    out.extend_from_slice(call.name.as_bytes());
    out.extend_from_slice(&call.seq.to_be_bytes());
    match call.name.as_str() {
        "send" => {}
        "isStarted" => {
            // success (field 0): true
            out.extend_from_slice(&[T_BOOL, 0, 0, 1]);
        }
        other => {
            // TApplicationException { 1: string message, 2: i32 type = UNKNOWN_METHOD (1) }
            let m = format!("unknown method {other}");
            out.extend_from_slice(&[T_STRING, 0, 1]);
            out.extend_from_slice(&(m.len() as i32).to_be_bytes());
            out.extend_from_slice(m.as_bytes());
            out.extend_from_slice(&[T_I32, 0, 2, 0, 0, 0, 1]);
        }
    }
    out.push(T_STOP);
    Some(out)
}

/// The `.fap` / `.bap` text lines of a frame (Greta Java's layout: FAPs 1 and 2 one value each):
/// the mask line of `mask_len` entries and the value line. Parameters beyond the mask are left
/// out.
pub fn frame_lines(frame: &ParamFrame, mask_len: usize) -> (String, String) {
    let mut mask = vec!["0"; mask_len];
    let mut values = frame.number.to_string();
    for &(p, _) in &frame.set {
        if (1..=mask_len).contains(&p) {
            mask[p - 1] = "1";
        }
    }
    let mut set: Vec<&(usize, i32)> = frame.set.iter().filter(|(p, _)| *p <= mask_len).collect();
    set.sort_by_key(|(p, _)| *p);
    for (_, v) in set {
        values.push(' ');
        values.push_str(&v.to_string());
    }
    (mask.join(" "), values)
}

#[cfg(test)]
pub(crate) mod tests {
    use super::*;

    /// A `send(Message)` call as Greta's sender writes it (binary protocol), for tests.
    pub(crate) fn send_call(seq: i32, kind: &str, frames: &[(i32, Vec<(bool, i32)>)]) -> Vec<u8> {
        let mut b = Vec::new();
        let string = |b: &mut Vec<u8>, s: &str| {
            b.extend_from_slice(&(s.len() as i32).to_be_bytes());
            b.extend_from_slice(s.as_bytes());
        };
        b.extend_from_slice(&(VERSION_1 | u32::from(CALL)).to_be_bytes());
        string(&mut b, "send");
        b.extend_from_slice(&seq.to_be_bytes());
        b.extend_from_slice(&[T_STRUCT, 0, 1]);
        b.extend_from_slice(&[T_STRING, 0, 1]);
        string(&mut b, kind);
        b.extend_from_slice(&[T_STRING, 0, 2]);
        string(&mut b, "request-1");
        b.extend_from_slice(&[T_I64, 0, 3]);
        b.extend_from_slice(&1234i64.to_be_bytes());
        b.extend_from_slice(&[T_LIST, 0, 4, T_STRUCT]);
        b.extend_from_slice(&(frames.len() as i32).to_be_bytes());
        for (number, params) in frames {
            b.extend_from_slice(&[T_LIST, 0, 1, T_STRUCT]);
            b.extend_from_slice(&(params.len() as i32).to_be_bytes());
            for (mask, value) in params {
                b.extend_from_slice(&[T_BOOL, 0, 1, u8::from(*mask)]);
                b.extend_from_slice(&[T_I32, 0, 2]);
                b.extend_from_slice(&value.to_be_bytes());
                b.push(T_STOP);
            }
            b.extend_from_slice(&[T_I32, 0, 2]);
            b.extend_from_slice(&number.to_be_bytes());
            b.push(T_STOP);
        }
        b.push(T_STOP); // Message
        b.push(T_STOP); // args
        b
    }

    #[test]
    fn a_greta_send_call_reads_back_and_is_answered() {
        let mut params = vec![(false, 0); 69];
        params[3] = (true, 120);
        params[1] = (true, 7);
        let bytes = send_call(9, "FAPFrames", &[(4, params.clone()), (5, params)]);
        let call = read_call(&bytes).unwrap();
        assert_eq!((call.name.as_str(), call.seq, call.kind), ("send", 9, CALL));
        assert_eq!(call.len, bytes.len());
        let m = call.message.clone().unwrap();
        assert_eq!(m.kind, "FAPFrames");
        assert_eq!(m.frames.len(), 2);
        assert_eq!(m.frames[0].number, 4);
        assert_eq!(m.frames[0].set, vec![(1, 7), (3, 120)]);
        assert_eq!(m.frames[0].entries, 69);
        let (mask, values) = frame_lines(&m.frames[0], 68);
        assert_eq!(mask.split(' ').filter(|t| *t == "1").count(), 2);
        assert!(mask.starts_with("1 0 1 0"));
        assert_eq!(values, "4 7 120");
        // The reply: version|REPLY, the name, the sequence id, an empty result.
        let r = reply(&call).unwrap();
        assert_eq!(&r[..4], &[0x80, 0x01, 0, REPLY]);
        assert_eq!(&r[r.len() - 5..], &[0, 0, 0, 9, T_STOP]);
        // Every cut of the message is refused, never a panic.
        for n in 0..bytes.len() {
            assert!(read_call(&bytes[..n]).is_err(), "cut at {n}");
        }
    }

    #[test]
    fn lengths_that_exceed_the_message_and_deep_nesting_are_refused() {
        let mut bytes = send_call(1, "BAPFrames", &[(0, vec![(true, 1)])]);
        // The frame list's length: make it claim a billion frames.
        let at = bytes
            .windows(4)
            .position(|w| w == [T_LIST, 0, 4, T_STRUCT])
            .unwrap()
            + 4;
        bytes[at..at + 4].copy_from_slice(&1_000_000_000i32.to_be_bytes());
        assert!(matches!(
            read_call(&bytes),
            Err(ThriftError::Truncated { .. })
        ));
        // A field of nested lists 100 deep inside the arguments.
        let mut b = Vec::new();
        b.extend_from_slice(&(VERSION_1 | u32::from(CALL)).to_be_bytes());
        b.extend_from_slice(&4i32.to_be_bytes());
        b.extend_from_slice(b"ping");
        b.extend_from_slice(&0i32.to_be_bytes());
        b.extend_from_slice(&[T_LIST, 0, 7]);
        for _ in 0..100 {
            b.extend_from_slice(&[T_LIST, 0, 0, 0, 1]);
        }
        let e = read_call(&b).unwrap_err();
        assert!(
            matches!(&e, ThriftError::Bad { what, .. } if what.contains("too deep"))
                || matches!(e, ThriftError::Truncated { .. }),
            "{e:?}"
        );
        // An unknown method is answered with an exception.
        let call = Call {
            name: "ping".into(),
            kind: CALL,
            seq: 3,
            message: None,
            len: 0,
        };
        assert_eq!(reply(&call).unwrap()[3], EXCEPTION);
    }
}
