//! paddysim's own protocol, version [`VERSION`] (`docs/serve-protocol.md` is its
//! document): length-prefixed frames over TCP. A frame is a 4-byte big-endian length `L`
//! (1 ≤ `L` ≤ [`MAX_FRAME`]), then `L` bytes: a kind byte and the body. Kind `J`: a JSON
//! object with a `type`; kind `N` (machine to controller only): the sentence's arrival
//! time as an 8-byte big-endian IEEE double, then the sentence exactly as the receiver
//! sent it.
//!
//! The machine speaks first (`hello`, with the scenario), the controller answers with its
//! own `hello` (the version, and whether it runs the steering servo itself); then the
//! machine streams its sensor data and requests (`pot`, `tick`), the controller sends
//! `command`s, and the machine ends with `end` (the run's summary).

use super::link::{self, counts, Command, Incoming, MachineReport, Peer, Shared, Steering};
use controller::controller::{AttitudeSample, BrakeCommand, RearWheel, Status};
use controller::guidance::PidTerms;
use controller::servo::StepperCommand;
use controller::uturn::Mode;
use serde::{Deserialize, Serialize};
use serde_json::Value;
use std::io::{self, BufWriter, Read, Write};
use std::net::TcpStream;
use std::sync::mpsc::SyncSender;
use std::time::Duration;

/// The protocol's version; a controller's hello must give it.
pub const VERSION: u32 = 1;
/// The protocol's name in the hello.
pub const PROTOCOL: &str = "paddysim-serve";
/// The longest frame, bytes (kind byte and body): a hello with a large scenario fits.
pub const MAX_FRAME: usize = 1 << 20;
/// A frame's kinds.
const KIND_JSON: u8 = b'J';
const KIND_NMEA: u8 = b'N';
/// The largest front-wheel angle a command may ask for, rad (90°: past any machine's lock).
const MAX_ANGLE_RAD: f64 = std::f64::consts::FRAC_PI_2;
/// The largest speed a command may ask for, m/s (a transplanter plants below 1.5 m/s).
const MAX_SPEED_MPS: f64 = 5.0;

/// Which side runs the steering servo (the controller's hello says).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum ServoSide {
    /// The machine's own servo drives to the commanded angle (the default).
    #[default]
    Machine,
    /// The controller answers every potentiometer reading with a stepper command.
    Client,
}

/// The controller's hello.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct ClientHello {
    #[serde(rename = "type")]
    _type: String,
    version: u32,
    #[serde(default)]
    servo: ServoSide,
    #[serde(default)]
    name: Option<String>,
}

/// A stepper command on the wire.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct WireStepper {
    rate_hz: f64,
    direction: WireDirection,
}

#[derive(Debug, Clone, Copy, Deserialize)]
#[serde(rename_all = "snake_case")]
enum WireDirection {
    Positive,
    Negative,
}

#[derive(Debug, Clone, Copy, Deserialize)]
#[serde(rename_all = "snake_case")]
enum WireWheel {
    Left,
    Right,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct WireBrake {
    wheel: WireWheel,
    fraction: f64,
}

/// The part of a controller's status the simulation reads.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct WireStatus {
    mode: String,
    pass: u32,
    #[serde(default)]
    estimate: Option<[f64; 6]>,
    #[serde(default)]
    offset_m: Option<f64>,
    #[serde(default)]
    target_angle_rad: Option<f64>,
    steer_target_rad: f64,
    #[serde(default)]
    brake: Option<WireBrake>,
}

/// A `command`.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct WireCommand {
    #[serde(rename = "type")]
    _type: String,
    #[serde(default)]
    answers: Option<u64>,
    #[serde(default)]
    steer_angle_rad: Option<f64>,
    #[serde(default)]
    stepper: Option<WireStepper>,
    #[serde(default)]
    speed_mps: Option<f64>,
    #[serde(default)]
    status: Option<WireStatus>,
}

/// Why a controller's frame was not taken.
#[derive(Debug, Clone, PartialEq)]
pub enum Refusal {
    /// It does not parse (not JSON, not an object, no `type`, a field of the wrong type).
    Malformed(String),
    /// Its `type` is none the protocol knows.
    Unknown(String),
    /// It parses but a value is refused.
    Refused(String),
}

/// A controller's frame, read.
#[derive(Debug, Clone, PartialEq)]
pub enum ClientMessage {
    /// Its hello.
    Hello {
        /// The version it speaks.
        version: u32,
        /// Who runs the servo.
        servo: ServoSide,
        /// What it calls itself, if it says.
        name: Option<String>,
    },
    /// A command.
    Command {
        /// The request it answers.
        answers: Option<u64>,
        /// The command.
        command: Command,
    },
    /// The end of the session.
    Bye,
}

/// A controller's frame (kind byte and body) read.
pub fn parse_client_frame(frame: &[u8]) -> Result<ClientMessage, Refusal> {
    let Some((&kind, body)) = frame.split_first() else {
        return Err(Refusal::Malformed("an empty frame".into()));
    };
    if kind != KIND_JSON {
        return Err(Refusal::Malformed(format!(
            "frame kind 0x{kind:02x}: a controller sends JSON frames (kind 'J') only"
        )));
    }
    let value: Value =
        serde_json::from_slice(body).map_err(|e| Refusal::Malformed(format!("not JSON: {e}")))?;
    let Some(kind) = value.get("type").and_then(Value::as_str).map(str::to_owned) else {
        return Err(Refusal::Malformed(
            "not a JSON object with a string `type`".into(),
        ));
    };
    let malformed = |e: serde_json::Error| Refusal::Malformed(format!("{kind}: {e}"));
    match kind.as_str() {
        "hello" => {
            let h: ClientHello = serde_json::from_value(value).map_err(malformed)?;
            Ok(ClientMessage::Hello {
                version: h.version,
                servo: h.servo,
                name: h.name,
            })
        }
        "command" => {
            let c: WireCommand = serde_json::from_value(value).map_err(malformed)?;
            Ok(ClientMessage::Command {
                answers: c.answers,
                command: command_of(c).map_err(Refusal::Refused)?,
            })
        }
        "bye" => Ok(ClientMessage::Bye),
        other => Err(Refusal::Unknown(format!("unknown message type {other:?}"))),
    }
}

/// A finite number in `[lo, hi]`, or why not.
fn within(name: &str, x: f64, lo: f64, hi: f64) -> Result<f64, String> {
    if x.is_finite() && (lo..=hi).contains(&x) {
        Ok(x)
    } else {
        Err(format!("{name} = {x}: must be within [{lo}, {hi}]"))
    }
}

/// The command of a `command` message, its values checked.
fn command_of(c: WireCommand) -> Result<Command, String> {
    let steering = match (c.steer_angle_rad, c.stepper) {
        (Some(_), Some(_)) => return Err("give steer_angle_rad or stepper, not both".into()),
        (Some(a), None) => Some(Steering::AngleRad(within(
            "steer_angle_rad",
            a,
            -MAX_ANGLE_RAD,
            MAX_ANGLE_RAD,
        )?)),
        (None, Some(s)) => {
            let hz = within("stepper.rate_hz", s.rate_hz, 0.0, f64::MAX)?;
            Some(Steering::RateHz(match s.direction {
                WireDirection::Positive => hz,
                WireDirection::Negative => -hz,
            }))
        }
        (None, None) => None,
    };
    let speed_mps = match c.speed_mps {
        Some(v) => Some(within("speed_mps", v, 0.0, MAX_SPEED_MPS)?),
        None => None,
    };
    let status = match c.status {
        Some(s) => Some(Box::new(status_of(s, &steering)?)),
        None => None,
    };
    Ok(Command {
        steering,
        speed_mps,
        status,
    })
}

/// A full [`Status`] from the part on the wire (what the simulation does not read left at
/// rest).
fn status_of(s: WireStatus, steering: &Option<Steering>) -> Result<Status, String> {
    let mode = Mode::parse(&s.mode).ok_or_else(|| {
        format!(
            "status.mode = {:?}: one of waiting, row, uturn, acquire, finished",
            s.mode
        )
    })?;
    let finite = |name: &str, x: Option<f64>| match x {
        Some(v) => within(name, v, f64::MIN, f64::MAX).map(Some),
        None => Ok(None),
    };
    let brake = match s.brake {
        Some(b) => Some(BrakeCommand {
            wheel: match b.wheel {
                WireWheel::Left => RearWheel::Left,
                WireWheel::Right => RearWheel::Right,
            },
            fraction: within("status.brake.fraction", b.fraction, 0.0, 1.0)?,
        }),
        None => None,
    };
    let command = match steering {
        Some(Steering::RateHz(hz)) => StepperCommand::from_signed_rate_hz(*hz),
        _ => StepperCommand::STOP,
    };
    Ok(Status {
        t_s: 0.0,
        mode,
        pass: s.pass,
        estimate: s.estimate,
        covariance: None,
        offset_m: finite("status.offset_m", s.offset_m)?,
        relative_heading_rad: None,
        target_angle_rad: finite("status.target_angle_rad", s.target_angle_rad)?,
        pid: PidTerms::default(),
        stationary_active: false,
        steer_target_rad: within(
            "status.steer_target_rad",
            s.steer_target_rad,
            -MAX_ANGLE_RAD,
            MAX_ANGLE_RAD,
        )?,
        steer_measured_rad: None,
        command,
        brake,
        fix_quality: None,
        fix_age_s: None,
        degraded: false,
        heading_offset_rad: 0.0,
        nmea_errors: 0,
        fixes_used: 0,
        // The client commands its speed as `speed_mps`; the machine reads nothing of a
        // speed law's state.
        speed: None,
    })
}

/// One frame (kind and body) written.
pub fn write_frame(w: &mut impl Write, kind: u8, body: &[u8]) -> io::Result<()> {
    let len = u32::try_from(body.len() + 1)
        .map_err(|_| io::Error::new(io::ErrorKind::InvalidInput, "frame too long"))?;
    w.write_all(&len.to_be_bytes())?;
    w.write_all(&[kind])?;
    w.write_all(body)
}

/// A JSON frame.
pub fn write_json(w: &mut impl Write, value: &impl Serialize) -> io::Result<()> {
    let body = serde_json::to_vec(value).map_err(io::Error::other)?;
    write_frame(w, KIND_JSON, &body)
}

/// What reading one frame gave.
#[derive(Debug)]
pub enum ReadFrame {
    /// A frame: its kind byte and body.
    Frame(Vec<u8>),
    /// The stream ended cleanly between frames.
    Closed,
    /// The stream ended inside a frame.
    Truncated,
    /// A length of 0 or over [`MAX_FRAME`]: the framing is lost.
    BadLength(u32),
}

/// Read as much of `buf` as the stream gives: the bytes read.
fn read_full(r: &mut impl Read, buf: &mut [u8]) -> io::Result<usize> {
    let mut got = 0;
    while got < buf.len() {
        match r.read(&mut buf[got..]) {
            Ok(0) => break,
            Ok(n) => got += n,
            Err(e) if e.kind() == io::ErrorKind::Interrupted => {}
            Err(e) => return Err(e),
        }
    }
    Ok(got)
}

/// The next frame of `r`.
pub fn read_frame(r: &mut impl Read) -> io::Result<ReadFrame> {
    let mut len = [0u8; 4];
    match read_full(r, &mut len)? {
        0 => return Ok(ReadFrame::Closed),
        4 => {}
        _ => return Ok(ReadFrame::Truncated),
    }
    let n = u32::from_be_bytes(len);
    if n == 0 || n as usize > MAX_FRAME {
        return Ok(ReadFrame::BadLength(n));
    }
    let mut frame = vec![0u8; n as usize];
    if read_full(r, &mut frame)? < frame.len() {
        return Ok(ReadFrame::Truncated);
    }
    Ok(ReadFrame::Frame(frame))
}

/// The machine's messages (JSON frames).
#[derive(Serialize)]
#[serde(tag = "type", rename_all = "snake_case")]
enum MachineMessage<'a> {
    Attitude {
        t_s: f64,
        heading_rad: f64,
        yaw_rate_radps: f64,
        roll_rad: f64,
        pitch_rad: f64,
    },
    Pot {
        t_s: f64,
        counts: u16,
        angle_rad: f64,
        request: Option<u64>,
    },
    Tick {
        t_s: f64,
        request: u64,
    },
    Error {
        message: &'a str,
    },
}

/// An `error` frame, sent before the machine closes a link it refuses.
pub fn write_error(w: &mut impl Write, message: &str) -> io::Result<()> {
    write_json(w, &MachineMessage::Error { message })?;
    w.flush()
}

/// The machine's end of a native link.
pub struct TcpPeer {
    out: BufWriter<TcpStream>,
    servo: ServoSide,
}

impl TcpPeer {
    /// The peer writing to `stream`, the servo where the hello said.
    pub fn new(stream: TcpStream, servo: ServoSide) -> Self {
        TcpPeer {
            out: BufWriter::with_capacity(64 * 1024, stream),
            servo,
        }
    }
}

impl Peer for TcpPeer {
    fn nmea(&mut self, t_s: f64, sentence: &[u8]) -> io::Result<()> {
        let mut body = Vec::with_capacity(8 + sentence.len());
        body.extend_from_slice(&t_s.to_be_bytes());
        body.extend_from_slice(sentence);
        write_frame(&mut self.out, KIND_NMEA, &body)
    }

    fn attitude(&mut self, t_s: f64, a: &AttitudeSample) -> io::Result<()> {
        write_json(
            &mut self.out,
            &MachineMessage::Attitude {
                t_s,
                heading_rad: a.heading_rad,
                yaw_rate_radps: a.yaw_rate_radps,
                roll_rad: a.roll_rad,
                pitch_rad: a.pitch_rad,
            },
        )
    }

    fn pot(
        &mut self,
        t_s: f64,
        counts: u16,
        angle_rad: f64,
        request: Option<u64>,
    ) -> io::Result<()> {
        write_json(
            &mut self.out,
            &MachineMessage::Pot {
                t_s,
                counts,
                angle_rad,
                request,
            },
        )
    }

    fn tick(&mut self, t_s: f64, request: u64, _machine: &MachineReport) -> io::Result<()> {
        write_json(&mut self.out, &MachineMessage::Tick { t_s, request })
    }

    fn flush(&mut self) -> io::Result<()> {
        self.out.flush()
    }

    fn servo_on_client(&self) -> bool {
        self.servo == ServoSide::Client
    }
}

/// The controller's hello on `stream`, read within `timeout`: the servo side and the
/// controller's name, or why the handshake is refused.
pub fn read_hello(
    stream: &mut TcpStream,
    timeout: Duration,
) -> Result<(ServoSide, Option<String>), String> {
    stream
        .set_read_timeout(Some(timeout))
        .map_err(|e| e.to_string())?;
    let frame = match read_frame(stream) {
        Ok(ReadFrame::Frame(f)) => f,
        Ok(other) => return Err(format!("no hello: {other:?}")),
        Err(e) => return Err(format!("no hello within {} s: {e}", timeout.as_secs_f64())),
    };
    stream.set_read_timeout(None).map_err(|e| e.to_string())?;
    match parse_client_frame(&frame) {
        Ok(ClientMessage::Hello {
            version,
            servo,
            name,
        }) if version == VERSION => Ok((servo, name)),
        Ok(ClientMessage::Hello { version, .. }) => Err(format!(
            "protocol version {version}: this machine speaks version {VERSION}"
        )),
        Ok(_) => Err("the first message must be a hello".into()),
        Err(e) => Err(format!("the hello does not parse: {e:?}")),
    }
}

/// The reader thread of a native link: every frame from `stream` read, counted and handed
/// on, until the link ends or the simulation has gone.
pub fn read_loop(mut stream: TcpStream, tx: &SyncSender<Incoming>, shared: &Shared) {
    let gone = |why: String| {
        counts(shared).link_lost.get_or_insert(why.clone());
        link::hand_on(tx, shared, Incoming::Gone(why), link::WhenFull::Wait);
    };
    loop {
        let frame = match read_frame(&mut stream) {
            Ok(ReadFrame::Frame(f)) => f,
            Ok(ReadFrame::Closed) => return gone("the controller closed the link".into()),
            Ok(ReadFrame::Truncated) => {
                counts(shared).truncated += 1;
                return gone("the link ended inside a frame".into());
            }
            Ok(ReadFrame::BadLength(n)) => {
                counts(shared).oversize += 1;
                return gone(format!("a frame length of {n} bytes (1 to {MAX_FRAME})"));
            }
            Err(e) => return gone(format!("reading failed: {e}")),
        };
        counts(shared).received += 1;
        let message = match parse_client_frame(&frame) {
            Ok(ClientMessage::Command { answers, command }) => {
                Incoming::Command { answers, command }
            }
            Ok(ClientMessage::Bye) => Incoming::Bye,
            Ok(ClientMessage::Hello { .. }) => {
                counts(shared).unknown += 1;
                continue;
            }
            Err(Refusal::Malformed(_)) => {
                counts(shared).malformed += 1;
                continue;
            }
            Err(Refusal::Unknown(_)) => {
                counts(shared).unknown += 1;
                continue;
            }
            Err(Refusal::Refused(_)) => {
                counts(shared).refused += 1;
                continue;
            }
        };
        if !link::hand_on(tx, shared, message, link::WhenFull::Wait) {
            return;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn frame(json: &str) -> Vec<u8> {
        let mut f = vec![KIND_JSON];
        f.extend_from_slice(json.as_bytes());
        f
    }

    /// One line per shape: the frame and what it reads as.
    fn check(json: &str, expect: &str) {
        let got = format!("{:?}", parse_client_frame(&frame(json)));
        assert!(got.contains(expect), "{json}: {got}");
    }

    #[test]
    fn commands_are_read_and_refused_by_field() {
        check(
            r#"{"type":"command","answers":3,"steer_angle_rad":0.1}"#,
            "AngleRad(0.1)",
        );
        check(
            r#"{"type":"command","stepper":{"rate_hz":200.5,"direction":"negative"}}"#,
            "RateHz(-200.5)",
        );
        check(
            r#"{"type":"command","steer_angle_rad":0.1,"stepper":{"rate_hz":1,"direction":"positive"}}"#,
            "Refused(\"give steer_angle_rad or stepper",
        );
        check(
            r#"{"type":"command","steer_angle_rad":2.0}"#,
            "Refused(\"steer_angle_rad = 2",
        );
        check(
            r#"{"type":"command","speed_mps":-1}"#,
            "Refused(\"speed_mps = -1",
        );
        check(
            r#"{"type":"command","status":{"mode":"flying","pass":0,"steer_target_rad":0}}"#,
            "Refused(\"status.mode = \\\"flying\\\"",
        );
        check(
            r#"{"type":"command","steer":1}"#,
            "Malformed(\"command: unknown field",
        );
        check(r#"{"type":"launch"}"#, "Unknown(");
        check(r#"[1,2]"#, "Malformed(\"not a JSON object");
        check(r#"{"type":"comm"#, "Malformed(\"not JSON");
        check(r#"{"type":"bye"}"#, "Bye");
        check(
            r#"{"type":"hello","version":1,"servo":"client"}"#,
            "servo: Client",
        );
    }

    #[test]
    fn frames_round_trip_and_cut_frames_are_told_apart() {
        let mut buf = Vec::new();
        write_frame(&mut buf, KIND_JSON, b"{}").unwrap();
        let got = read_frame(&mut buf.as_slice()).unwrap();
        assert!(matches!(got, ReadFrame::Frame(f) if f == b"J{}"));
        assert!(matches!(
            read_frame(&mut &buf[..5]).unwrap(),
            ReadFrame::Truncated
        ));
        assert!(matches!(
            read_frame(&mut &buf[..2]).unwrap(),
            ReadFrame::Truncated
        ));
        assert!(matches!(
            read_frame(&mut &[][..]).unwrap(),
            ReadFrame::Closed
        ));
        let huge = (MAX_FRAME as u32 + 1).to_be_bytes();
        assert!(matches!(
            read_frame(&mut &huge[..]).unwrap(),
            ReadFrame::BadLength(_)
        ));
    }
}
