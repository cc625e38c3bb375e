//! `batting serve`: the robot's loop behind a JSON-lines stream (standard input and output,
//! or one TCP client at a time on loopback). The protocol and all state are the library's
//! [`batting::stream::Session`] around [`batting::robot::RobotLoop`]; this file only reads
//! bounded lines and writes answers.

use crate::trials::{experiment, CommonArgs};
use batting::robot::{LoopSettings, RobotLoop};
use batting::stream::{Session, StreamSettings, MAX_LINE_BYTES};
use batting::BattingError;
use batting_sim::Policy;
use std::io::{BufRead, BufReader, BufWriter, Write};

/// `batting serve`.
#[derive(clap::Args, Debug, Clone)]
pub struct ServeArgs {
    /// The robot's belief, as for `batting trial`: object or scenario, policy (replan, the
    /// default, or paper), noise (what the estimator assumes), drag, latency, prediction.
    #[command(flatten)]
    pub common: CommonArgs,
    /// Serve one TCP client at a time on this loopback address (e.g. 127.0.0.1:7878; port 0
    /// picks one, printed on stderr) instead of standard input and output.
    #[arg(long)]
    pub listen: Option<String>,
    /// Rate of the `command` lines, the joint reference (Hz).
    #[arg(long, default_value_t = 500.0)]
    pub command_rate: f64,
    /// Wall-clock deadline of a plan: `frame` (the camera's frame interval: ready by the next
    /// frame), `none`, or seconds. A late plan is reported `"late": true` and not adopted.
    #[arg(long, default_value = "frame")]
    pub deadline: String,
}

/// The session every connection (or standard input) starts from.
fn session(args: &ServeArgs) -> Result<Session, BattingError> {
    let exp = experiment(&args.common)?;
    if exp.settings.policy == Policy::Perfect {
        return Err(BattingError::field(
            "policy",
            "serve takes camera frames: use paper or replan",
        ));
    }
    let frame_interval = 1.0 / exp.ekf_camera.settings.frame_rate;
    let deadline = match args.deadline.as_str() {
        "frame" => Some(frame_interval),
        "none" => None,
        s => Some(s.parse::<f64>().map_err(|_| {
            BattingError::field(
                "deadline",
                format!("must be frame, none or seconds, got `{s}`"),
            )
        })?),
    };
    let settings = LoopSettings {
        deadline,
        ..exp.robot_loop_settings()
    };
    let robot = RobotLoop::new(exp.problem.clone(), exp.belief(), settings)?;
    Session::new(
        robot,
        exp.ekf_camera.clone(),
        StreamSettings {
            command_rate: args.command_rate,
        },
    )
}

/// One line read with at most `max` bytes kept.
enum Line {
    /// A whole line (without its newline).
    Text(String),
    /// A line longer than `max` bytes (its length), discarded.
    TooLong(usize),
    /// Bytes that are not UTF-8.
    NotUtf8,
}

/// Read one line, keeping at most `max` bytes in memory; `None` at the end of input.
fn read_line(r: &mut impl BufRead, buf: &mut Vec<u8>, max: usize) -> std::io::Result<Option<Line>> {
    buf.clear();
    let mut total = 0usize;
    let mut any = false;
    loop {
        let chunk = r.fill_buf()?;
        if chunk.is_empty() {
            break;
        }
        any = true;
        let (part, done) = match chunk.iter().position(|&b| b == b'\n') {
            Some(i) => (&chunk[..i], Some(i + 1)),
            None => (chunk, None),
        };
        total += part.len();
        if buf.len() < max + 1 {
            let room = (max + 1 - buf.len()).min(part.len());
            buf.extend_from_slice(&part[..room]);
        }
        let used = done.unwrap_or(chunk.len());
        r.consume(used);
        if done.is_some() {
            break;
        }
    }
    if !any {
        return Ok(None);
    }
    if total > max {
        return Ok(Some(Line::TooLong(total)));
    }
    if buf.last() == Some(&b'\r') {
        buf.pop();
    }
    Ok(Some(match std::str::from_utf8(buf) {
        Ok(s) => Line::Text(s.to_string()),
        Err(_) => Line::NotUtf8,
    }))
}

/// Answer every line of `input` on `output` until the input ends.
fn serve_stream(
    mut session: Session,
    input: &mut impl BufRead,
    output: &mut impl Write,
) -> std::io::Result<()> {
    let mut buf = Vec::with_capacity(MAX_LINE_BYTES + 1);
    let mut out = Vec::new();
    while let Some(line) = read_line(input, &mut buf, MAX_LINE_BYTES)? {
        out.clear();
        match line {
            Line::Text(t) => session.handle_line(&t, &mut out),
            Line::TooLong(n) => out.push(session.reject_long_line(n)),
            Line::NotUtf8 => out.push(session.reject_line("not UTF-8 text")),
        }
        for o in &out {
            writeln!(output, "{}", o.to_line())?;
        }
        output.flush()?;
    }
    Ok(())
}

/// Run `batting serve`.
pub fn run(args: ServeArgs) -> Result<u8, BattingError> {
    let template = session(&args)?;
    let io_error = |e: std::io::Error| BattingError::Parse(format!("serve: {e}"));
    match &args.listen {
        None => {
            let stdin = std::io::stdin();
            let stdout = std::io::stdout();
            let mut w = BufWriter::new(stdout.lock());
            match serve_stream(template, &mut stdin.lock(), &mut w) {
                Err(e) if e.kind() == std::io::ErrorKind::BrokenPipe => Ok(0),
                other => other.map(|_| 0).map_err(io_error),
            }
        }
        Some(addr) => {
            let addr: std::net::SocketAddr = addr.parse().map_err(|_| {
                BattingError::field(
                    "listen",
                    format!("must be IP:PORT on loopback, got `{addr}`"),
                )
            })?;
            if !addr.ip().is_loopback() {
                return Err(BattingError::field(
                    "listen",
                    format!("only loopback addresses are served, got {}", addr.ip()),
                ));
            }
            let listener = std::net::TcpListener::bind(addr).map_err(io_error)?;
            let local = listener.local_addr().map_err(io_error)?;
            eprintln!("batting serve: listening on {local}");
            for stream in listener.incoming() {
                let Ok(stream) = stream else { continue };
                let Ok(reader) = stream.try_clone() else {
                    continue;
                };
                let mut w = BufWriter::new(stream);
                // A client that goes away ends its session, not the server.
                let _ = serve_stream(template.clone(), &mut BufReader::new(reader), &mut w);
            }
            Ok(0)
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn long_lines_are_measured_not_kept() {
        let long = "x".repeat(3 * MAX_LINE_BYTES);
        let text = format!("short\n{long}\nlast");
        let mut r = std::io::BufReader::with_capacity(1024, text.as_bytes());
        let mut buf = Vec::new();
        let lines: Vec<_> =
            std::iter::from_fn(|| read_line(&mut r, &mut buf, MAX_LINE_BYTES).unwrap())
                .map(|l| match l {
                    Line::Text(t) => t,
                    Line::TooLong(n) => format!("too long {n}"),
                    Line::NotUtf8 => "bad".into(),
                })
                .collect();
        assert_eq!(
            lines,
            [
                "short".to_string(),
                format!("too long {}", 3 * MAX_LINE_BYTES),
                "last".into()
            ]
        );
        assert!(buf.capacity() <= 2 * (MAX_LINE_BYTES + 1));
    }
}
