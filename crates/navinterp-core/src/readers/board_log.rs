//! Parser for the thesis sensor board's text log.
//!
//! One sample per line, 12 comma-separated hexadecimal ADC counts (12 bit, 0..=4095), CRLF or LF
//! line ends, no time stamps (`shared/seed/DIGEST.md`, "The sensor board"). The parser streams the
//! file in chunks so that a 10-million-line log never has to sit in memory beside its output.
//!
//! Malformed lines are never silently dropped: every one is reported with its 1-based line number
//! and the reason. The logger is known to cut the first and the last line of a recording (the
//! original MATLAB import always dropped both), so a first or last line with too few fields, an empty
//! one, or a last line without its line end, is reported as *truncated* and dropped in either mode.
//! Any other malformed line is an error in [`Mode::Strict`] and is dropped (and reported) in
//! [`Mode::Skip`].

use std::fmt;
use std::fs::File;
use std::io::{self, Read};
use std::path::Path;

/// Number of ADC columns per line.
pub const COLUMNS: usize = 12;
/// Largest value of the 12-bit ADC.
pub const ADC_MAX: u16 = 4095;
/// How many bad lines a strict parse collects before it stops and reports them.
pub const STRICT_REPORT_LIMIT: usize = 10;
/// How many bad lines are kept with their details in skip mode (all are counted).
pub const SKIP_DETAIL_LIMIT: usize = 100_000;

const CHUNK_BYTES: usize = 8 << 20;

/// What to do with a malformed interior line.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Mode {
    /// Stop with an error naming the first bad lines.
    Strict,
    /// Drop bad lines, count them and keep their line numbers and reasons.
    Skip,
}

/// Why a line could not be read as a sample. Field numbers are 1-based.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum BadLineReason {
    /// The line holds nothing (or only a carriage return).
    Empty,
    /// Not 12 comma-separated fields.
    FieldCount { found: usize },
    /// A field is empty (two commas in a row, or a trailing comma).
    EmptyField { field: usize },
    /// A field holds a character that is not a hexadecimal digit.
    NotHex { field: usize, text: String },
    /// A field is hexadecimal but above the 12-bit ADC range.
    OutOfRange { field: usize, text: String },
    /// The final line of the file has no line end: the logger was cut off while writing it.
    NoLineEnd,
}

impl fmt::Display for BadLineReason {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            BadLineReason::Empty => write!(f, "empty line"),
            BadLineReason::FieldCount { found } => {
                write!(f, "{found} fields, expected {COLUMNS}")
            }
            BadLineReason::EmptyField { field } => write!(f, "field {field} is empty"),
            BadLineReason::NotHex { field, text } => {
                write!(f, "field {field} {text:?} is not hexadecimal")
            }
            BadLineReason::OutOfRange { field, text } => {
                write!(f, "field {field} {text:?} is outside the ADC range 0..{ADC_MAX:X} (0..{ADC_MAX})")
            }
            BadLineReason::NoLineEnd => write!(f, "no line end"),
        }
    }
}

/// Where a tolerated truncated line sits.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Edge {
    First,
    Last,
}

/// One malformed line.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct BadLine {
    /// 1-based line number in the file.
    pub line: u64,
    pub reason: BadLineReason,
    /// `Some` when the line is the file's first or last and was dropped as truncated by the logger.
    pub truncated: Option<Edge>,
}

impl fmt::Display for BadLine {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "line {}: {}", self.line, self.reason)?;
        match self.truncated {
            Some(Edge::First) => write!(f, " (truncated first line, dropped)"),
            Some(Edge::Last) => write!(f, " (truncated last line, dropped)"),
            None => Ok(()),
        }
    }
}

/// Everything read from one log.
#[derive(Debug, Clone, Default)]
pub struct BoardLog {
    /// Raw ADC counts, row-major, `n_samples() × COLUMNS`, in the file's column order.
    pub counts: Vec<u16>,
    /// 1-based source line of each sample (gaps where lines were dropped).
    pub line_numbers: Vec<u64>,
    /// Malformed lines with their reasons (details capped at [`SKIP_DETAIL_LIMIT`]).
    pub bad_lines: Vec<BadLine>,
    /// Number of malformed lines, including those beyond the detail cap.
    pub n_bad_lines: u64,
    /// Number of lines in the file (a final line without line end counts).
    pub n_lines: u64,
    /// Per column: samples at 0 or 4095 counts, i.e. at the ADC's rails (saturated).
    pub saturated: [u64; COLUMNS],
    /// Bytes read.
    pub n_bytes: u64,
}

impl BoardLog {
    pub fn n_samples(&self) -> usize {
        self.counts.len() / COLUMNS
    }
}

/// Parse errors. `BadLines` carries the first malformed lines of a strict parse.
#[derive(Debug, thiserror::Error)]
pub enum ParseError {
    #[error("{path}: cannot read: {source}")]
    Io { path: String, source: io::Error },
    #[error("{path}: malformed board-log lines (strict mode; skip mode drops and reports them): {}", join_lines(.bad))]
    BadLines { path: String, bad: Vec<BadLine> },
    #[error("{path}: {}", no_samples(*.n_lines, .bad))]
    NoSamples { path: String, n_lines: u64, bad: Vec<BadLine> },
}

fn join_lines(bad: &[BadLine]) -> String {
    bad.iter().map(|b| b.to_string()).collect::<Vec<_>>().join("; ")
}

/// Why there is no sample: an empty file says so (it has no line to name), otherwise the first
/// bad lines with their reasons.
fn no_samples(n_lines: u64, bad: &[BadLine]) -> String {
    if n_lines == 0 {
        return "empty file (0 bytes): a board log needs at least one sample line".to_string();
    }
    let n = bad.len().min(STRICT_REPORT_LIMIT);
    let reasons = if n == 0 { String::new() } else { format!(" ({})", join_lines(&bad[..n])) };
    format!("no valid sample line in {n_lines} lines{reasons}")
}

/// Options of a parse.
#[derive(Debug, Clone, Copy)]
pub struct ParseOptions {
    pub mode: Mode,
}

impl Default for ParseOptions {
    fn default() -> Self {
        ParseOptions { mode: Mode::Strict }
    }
}

/// Parse a log file. `progress` is called after each chunk with (bytes read, file size).
pub fn parse_file(
    path: &Path,
    options: ParseOptions,
    progress: &mut dyn FnMut(u64, u64),
) -> Result<BoardLog, ParseError> {
    let name = path.display().to_string();
    let io_err = |source| ParseError::Io { path: name.clone(), source };
    let file = File::open(path).map_err(io_err)?;
    let size = file.metadata().map_err(io_err)?.len();
    parse_reader(file, Some(size), options, &name, progress)
}

/// Parse an in-memory log (tests, small inputs).
pub fn parse_bytes(data: &[u8], options: ParseOptions) -> Result<BoardLog, ParseError> {
    parse_reader(data, Some(data.len() as u64), options, "<memory>", &mut |_, _| {})
}

/// Parse from any reader. `size_hint` (total bytes) lets the output be reserved once.
pub fn parse_reader<R: Read>(
    mut reader: R,
    size_hint: Option<u64>,
    options: ParseOptions,
    name: &str,
    progress: &mut dyn FnMut(u64, u64),
) -> Result<BoardLog, ParseError> {
    let mut state = State::new(options.mode);
    let mut buf = vec![0u8; CHUNK_BYTES];
    let mut filled = 0usize; // bytes in buf, the first `filled` are valid
    let mut reserved = false;
    let total = size_hint.unwrap_or(0);
    loop {
        let n = read_full(&mut reader, &mut buf[filled..])
            .map_err(|source| ParseError::Io { path: name.to_string(), source })?;
        state.log.n_bytes += n as u64;
        filled += n;
        let eof = n == 0 || filled < buf.len();
        // Complete lines end at the last '\n' of the buffer.
        let end = match buf[..filled].iter().rposition(|&b| b == b'\n') {
            Some(i) => i + 1,
            None if eof => 0,
            None => {
                // A single line longer than the buffer: grow and keep reading.
                buf.resize(buf.len() * 2, 0);
                continue;
            }
        };
        if !reserved {
            reserved = true;
            if let Some(size) = size_hint {
                state.reserve_for(size, &buf[..end]);
            }
        }
        state.parse_lines(&buf[..end]);
        if state.stopped {
            break;
        }
        buf.copy_within(end..filled, 0);
        filled -= end;
        progress(state.log.n_bytes, total);
        if eof {
            if filled > 0 {
                // A final line without line end: the logger was cut off while writing it.
                state.begin_line();
                let reason = match parse_line(&buf[..filled], &mut [0; COLUMNS]) {
                    Ok(()) => BadLineReason::NoLineEnd,
                    Err(reason) => reason,
                };
                state.bad(reason);
            }
            break;
        }
    }
    state.finish(name)
}

fn read_full<R: Read>(reader: &mut R, buf: &mut [u8]) -> io::Result<usize> {
    let mut n = 0;
    while n < buf.len() {
        match reader.read(&mut buf[n..]) {
            Ok(0) => break,
            Ok(k) => n += k,
            Err(e) if e.kind() == io::ErrorKind::Interrupted => {}
            Err(e) => return Err(e),
        }
    }
    Ok(n)
}

struct State {
    mode: Mode,
    log: BoardLog,
    /// The most recent line's defect, held back until we know whether it is the file's last line.
    pending: Option<BadLine>,
    /// Interior bad lines seen by a strict parse.
    strict_bad: Vec<BadLine>,
    stopped: bool,
}

impl State {
    fn new(mode: Mode) -> Self {
        State { mode, log: BoardLog::default(), pending: None, strict_bad: Vec::new(), stopped: false }
    }

    /// Reserve the output from the mean line length of the first chunk, so the arrays are
    /// allocated once (pages that stay unused are never touched, so over-reserving is cheap).
    fn reserve_for(&mut self, size: u64, first: &[u8]) {
        let lines = first.iter().filter(|&&b| b == b'\n').count().max(1);
        let mean = (first.len() / lines).max(2) as u64;
        let est = (size / mean) as usize + size.div_ceil(mean * 50) as usize + 16;
        self.log.counts.reserve_exact(est * COLUMNS);
        self.log.line_numbers.reserve_exact(est);
    }

    #[inline]
    fn begin_line(&mut self) {
        self.log.n_lines += 1;
        if let Some(prev) = self.pending.take() {
            self.commit_bad(prev);
        }
    }

    /// Parse complete lines (`data` ends with '\n'). Well-formed lines take a single-pass fast
    /// path; anything unusual goes through [`parse_line`], which also says what is wrong.
    fn parse_lines(&mut self, data: &[u8]) {
        let mut vals = [0u16; COLUMNS];
        let mut pos = 0;
        while pos < data.len() {
            self.begin_line();
            let rest = &data[pos..];
            let parsed = match fast_line(rest, &mut vals) {
                Some(len) => {
                    pos += len;
                    Ok(())
                }
                None => {
                    let end = rest.iter().position(|&b| b == b'\n').unwrap_or(rest.len());
                    pos += end + 1;
                    parse_line(&rest[..end], &mut vals)
                }
            };
            match parsed {
                Ok(()) => {
                    for (sat, &v) in self.log.saturated.iter_mut().zip(vals.iter()) {
                        *sat += u64::from(v == 0 || v == ADC_MAX);
                    }
                    self.log.counts.extend_from_slice(&vals);
                    self.log.line_numbers.push(self.log.n_lines);
                }
                Err(reason) => {
                    self.bad(reason);
                    if self.stopped {
                        return;
                    }
                }
            }
        }
    }

    fn bad(&mut self, reason: BadLineReason) {
        let line = self.log.n_lines;
        let edge_truncation =
            matches!(reason, BadLineReason::Empty | BadLineReason::FieldCount { .. } | BadLineReason::NoLineEnd);
        if line == 1 && edge_truncation {
            self.record(BadLine { line, reason, truncated: Some(Edge::First) });
        } else {
            self.pending = Some(BadLine { line, reason, truncated: None });
        }
    }

    /// A bad line followed by another line: it is interior.
    fn commit_bad(&mut self, bad: BadLine) {
        match self.mode {
            Mode::Strict => {
                self.strict_bad.push(bad.clone());
                self.record(bad);
                if self.strict_bad.len() >= STRICT_REPORT_LIMIT {
                    self.stopped = true;
                }
            }
            Mode::Skip => self.record(bad),
        }
    }

    fn record(&mut self, bad: BadLine) {
        self.log.n_bad_lines += 1;
        if self.log.bad_lines.len() < SKIP_DETAIL_LIMIT {
            self.log.bad_lines.push(bad);
        }
    }

    fn finish(mut self, name: &str) -> Result<BoardLog, ParseError> {
        // A strict parse that stopped early has not seen the rest of the file: its pending line
        // is neither known to be the last nor reported.
        let pending = if self.stopped { None } else { self.pending.take() };
        if let Some(mut last) = pending {
            let edge_truncation = matches!(
                last.reason,
                BadLineReason::Empty | BadLineReason::FieldCount { .. } | BadLineReason::NoLineEnd
            );
            if edge_truncation {
                last.truncated = Some(Edge::Last);
                self.record(last);
            } else {
                self.commit_bad(last);
            }
        }
        if !self.strict_bad.is_empty() {
            return Err(ParseError::BadLines { path: name.to_string(), bad: self.strict_bad });
        }
        if self.log.counts.is_empty() {
            return Err(ParseError::NoSamples {
                path: name.to_string(),
                n_lines: self.log.n_lines,
                bad: self.log.bad_lines,
            });
        }
        self.log.counts.shrink_to_fit();
        self.log.line_numbers.shrink_to_fit();
        Ok(self.log)
    }
}

/// Hex digit value of each byte, 0xFF for anything else.
const HEX: [u8; 256] = {
    let mut t = [0xFFu8; 256];
    let mut i = 0;
    while i < 10 {
        t[b'0' as usize + i] = i as u8;
        i += 1;
    }
    let mut i = 0;
    while i < 6 {
        t[b'a' as usize + i] = 10 + i as u8;
        t[b'A' as usize + i] = 10 + i as u8;
        i += 1;
    }
    t
};

/// The common case in one pass: twelve fields of one to three hex digits, comma-separated,
/// ending in "\r\n" or "\n". Returns the bytes consumed, or `None` to defer to [`parse_line`].
#[inline(always)]
fn fast_line(d: &[u8], out: &mut [u16; COLUMNS]) -> Option<usize> {
    let mut i = 0;
    for (f, slot) in out.iter_mut().enumerate() {
        let start = i;
        let mut acc = 0u16;
        while i < d.len() && i - start < 4 {
            let v = HEX[d[i] as usize];
            if v == 0xFF {
                break;
            }
            acc = (acc << 4) | u16::from(v);
            i += 1;
        }
        let digits = i - start;
        if digits == 0 || digits > 3 {
            return None;
        }
        *slot = acc;
        let sep = *d.get(i)?;
        i += 1;
        if f < COLUMNS - 1 {
            if sep != b',' {
                return None;
            }
        } else if sep == b'\r' {
            if *d.get(i)? != b'\n' {
                return None;
            }
            i += 1;
        } else if sep != b'\n' {
            return None;
        }
    }
    Some(i)
}

/// Parse one line (without '\n'; a trailing '\r' is allowed) into `out`.
#[inline]
pub fn parse_line(line: &[u8], out: &mut [u16; COLUMNS]) -> Result<(), BadLineReason> {
    let body = line.strip_suffix(b"\r").unwrap_or(line);
    let mut field = 0usize;
    let mut acc: u32 = 0;
    let mut digits = 0u32;
    for &b in body {
        let v = HEX[b as usize];
        if v != 0xFF {
            acc = (acc << 4) | u32::from(v);
            digits += 1;
            if acc > u32::from(ADC_MAX) {
                // checked per digit, so the shift can never overflow
                return Err(diagnose(body));
            }
        } else if b == b',' && digits > 0 && field < COLUMNS - 1 {
            out[field] = acc as u16;
            field += 1;
            acc = 0;
            digits = 0;
        } else {
            return Err(diagnose(body));
        }
    }
    if field != COLUMNS - 1 || digits == 0 {
        return Err(diagnose(body));
    }
    out[field] = acc as u16;
    Ok(())
}

/// Slow path: say exactly what is wrong with a line the fast path refused.
fn diagnose(body: &[u8]) -> BadLineReason {
    if body.is_empty() {
        return BadLineReason::Empty;
    }
    let fields: Vec<&[u8]> = body.split(|&b| b == b',').collect();
    if fields.len() != COLUMNS {
        return BadLineReason::FieldCount { found: fields.len() };
    }
    for (i, f) in fields.iter().enumerate() {
        let field = i + 1;
        let text = String::from_utf8_lossy(f).into_owned();
        if f.is_empty() {
            return BadLineReason::EmptyField { field };
        }
        if f.iter().any(|&b| HEX[b as usize] == 0xFF) {
            return BadLineReason::NotHex { field, text };
        }
        let value = f.iter().fold(0u64, |a, &b| a.saturating_mul(16).saturating_add(u64::from(HEX[b as usize])));
        if value > u64::from(ADC_MAX) {
            return BadLineReason::OutOfRange { field, text };
        }
    }
    unreachable!("diagnose() called on a valid line: {:?}", String::from_utf8_lossy(body))
}

#[cfg(test)]
mod tests {
    use super::*;

    const SAMPLE: &str = "933,7F5,7F9,840,886,7FD,7FB,224,269,58E,7CC,5D9";

    fn log_of(lines: &[&str], end: &str) -> Vec<u8> {
        let mut s = lines.join(end);
        s.push_str(end);
        s.into_bytes()
    }

    #[test]
    fn parses_the_thesis_listing_sample() {
        let log = parse_bytes(&log_of(&[SAMPLE, SAMPLE], "\r\n"), ParseOptions::default()).unwrap();
        assert_eq!(log.n_samples(), 2);
        assert_eq!(
            &log.counts[..COLUMNS],
            &[0x933, 0x7F5, 0x7F9, 0x840, 0x886, 0x7FD, 0x7FB, 0x224, 0x269, 0x58E, 0x7CC, 0x5D9]
        );
        assert_eq!(log.line_numbers, vec![1, 2]);
        assert_eq!(log.n_bad_lines, 0);
    }

    #[test]
    fn lf_and_crlf_give_the_same_counts() {
        let a = parse_bytes(&log_of(&[SAMPLE, "0,FFF,1,2,3,4,5,6,7,8,9,a"], "\n"), ParseOptions::default()).unwrap();
        let b = parse_bytes(&log_of(&[SAMPLE, "0,FFF,1,2,3,4,5,6,7,8,9,a"], "\r\n"), ParseOptions::default()).unwrap();
        assert_eq!(a.counts, b.counts);
        assert_eq!(a.saturated[0], 1);
        assert_eq!(a.saturated[1], 1);
        assert_eq!(a.saturated[2], 0);
    }

    #[test]
    fn strict_mode_names_interior_bad_lines() {
        let data =
            log_of(&[SAMPLE, SAMPLE, "933,7F5,7G9,840,886,7FD,7FB,224,269,58E,7CC,5D9", SAMPLE, "", SAMPLE], "\r\n");
        let err = parse_bytes(&data, ParseOptions::default()).unwrap_err();
        match err {
            ParseError::BadLines { bad, .. } => {
                assert_eq!(bad.len(), 2);
                assert_eq!(bad[0].line, 3);
                assert_eq!(bad[0].reason, BadLineReason::NotHex { field: 3, text: "7G9".into() });
                assert_eq!(bad[1].line, 5);
                assert_eq!(bad[1].reason, BadLineReason::Empty);
            }
            other => panic!("unexpected {other:?}"),
        }
    }

    #[test]
    fn truncated_first_and_last_lines_are_dropped_and_reported() {
        let data = format!("7CC,5D9\r\n{SAMPLE}\r\n{SAMPLE}\r\n933,7F5,7F");
        let log = parse_bytes(data.as_bytes(), ParseOptions::default()).unwrap();
        assert_eq!(log.n_samples(), 2);
        assert_eq!(log.line_numbers, vec![2, 3]);
        assert_eq!(log.n_bad_lines, 2);
        assert_eq!(
            log.bad_lines[0],
            BadLine { line: 1, reason: BadLineReason::FieldCount { found: 2 }, truncated: Some(Edge::First) }
        );
        assert_eq!(
            log.bad_lines[1],
            BadLine { line: 4, reason: BadLineReason::FieldCount { found: 3 }, truncated: Some(Edge::Last) }
        );
    }

    #[test]
    fn a_complete_last_line_without_line_end_is_reported() {
        let data = format!("{SAMPLE}\r\n{SAMPLE}");
        let log = parse_bytes(data.as_bytes(), ParseOptions::default()).unwrap();
        assert_eq!(log.n_samples(), 1);
        assert_eq!(log.bad_lines[0].reason, BadLineReason::NoLineEnd);
        assert_eq!(log.bad_lines[0].truncated, Some(Edge::Last));
    }

    #[test]
    fn skip_mode_keeps_going_and_counts() {
        let data = log_of(
            &[
                SAMPLE,
                "1000,7F5,7F9,840,886,7FD,7FB,224,269,58E,7CC,5D9",
                SAMPLE,
                "1,2,3",
                SAMPLE,
                "1,,3,4,5,6,7,8,9,A,B,C",
                SAMPLE,
            ],
            "\n",
        );
        let log = parse_bytes(&data, ParseOptions { mode: Mode::Skip }).unwrap();
        assert_eq!(log.n_samples(), 4);
        assert_eq!(log.line_numbers, vec![1, 3, 5, 7]);
        let reasons: Vec<_> = log.bad_lines.iter().map(|b| (b.line, b.reason.clone())).collect();
        assert_eq!(
            reasons,
            vec![
                (2, BadLineReason::OutOfRange { field: 1, text: "1000".into() }),
                (4, BadLineReason::FieldCount { found: 3 }),
                (6, BadLineReason::EmptyField { field: 2 }),
            ]
        );
    }

    #[test]
    fn leading_zeros_are_fine_but_values_above_4095_are_not() {
        let mut out = [0; COLUMNS];
        parse_line(b"0FFF,000000000001,2,3,4,5,6,7,8,9,A,b\r", &mut out).unwrap();
        assert_eq!(out, [4095, 1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11]);
        assert_eq!(
            parse_line(b"1,2,3,4,5,6,7,8,9,A,B,0000000001000", &mut out),
            Err(BadLineReason::OutOfRange { field: 12, text: "0000000001000".into() })
        );
        assert_eq!(
            parse_line(b"1,2,3,4,5,6,7,8,9,A,B,100000FFF", &mut out),
            Err(BadLineReason::OutOfRange { field: 12, text: "100000FFF".into() })
        );
    }

    #[test]
    fn strict_stops_after_the_report_limit() {
        let mut lines = vec![SAMPLE];
        lines.extend(std::iter::repeat_n("x", 30));
        lines.push(SAMPLE);
        let err = parse_bytes(&log_of(&lines, "\n"), ParseOptions::default()).unwrap_err();
        match err {
            ParseError::BadLines { bad, .. } => {
                assert_eq!(bad.len(), STRICT_REPORT_LIMIT);
                assert_eq!(bad[0].line, 2);
            }
            other => panic!("unexpected {other:?}"),
        }
    }

    #[test]
    fn chunk_boundaries_do_not_change_the_result() {
        // More than one chunk: lines straddle the 8 MiB boundary.
        let n = CHUNK_BYTES / SAMPLE.len() + 1000;
        let mut data = Vec::with_capacity(n * (SAMPLE.len() + 2));
        for i in 0..n {
            let first = format!("{:X}", i % 4096);
            data.extend_from_slice(first.as_bytes());
            data.extend_from_slice(&SAMPLE.as_bytes()[3..]);
            data.extend_from_slice(b"\r\n");
        }
        let log = parse_bytes(&data, ParseOptions::default()).unwrap();
        assert_eq!(log.n_samples(), n);
        for i in [0, 1, n / 2, n - 1] {
            assert_eq!(log.counts[i * COLUMNS] as usize, i % 4096);
            assert_eq!(log.line_numbers[i], i as u64 + 1);
        }
    }

    /// Found by the fuzzer (tests/proptest_fuzz.rs): an empty log said "no valid sample line in
    /// 0 lines" and named no reason.
    #[test]
    fn an_empty_log_says_it_is_empty() {
        for mode in [Mode::Strict, Mode::Skip] {
            let err = parse_bytes(b"", ParseOptions { mode }).unwrap_err();
            assert!(matches!(err, ParseError::NoSamples { n_lines: 0, .. }), "{err}");
            assert_eq!(err.to_string(), "<memory>: empty file (0 bytes): a board log needs at least one sample line");
        }
    }

    #[test]
    fn no_samples_is_an_error() {
        let err = parse_bytes(b"hello\n", ParseOptions { mode: Mode::Skip }).unwrap_err();
        assert!(matches!(err, ParseError::NoSamples { n_lines: 1, .. }), "{err}");
    }
}
