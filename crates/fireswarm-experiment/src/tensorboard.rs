//! TensorBoard event files, so that runs open in TensorBoard (or sync to W&B).
//!
//! No maintained Rust crate writes them, and the format is small: TFRecord framing (u64 length,
//! masked CRC-32C of the length, payload, masked CRC-32C of the payload) around `Event`
//! protocol buffers, the first holding the file version and the others scalar summaries. The
//! messages below carry only the fields we write, with TensorFlow's field numbers.

use std::{
    fs::File,
    io::{BufWriter, Write},
    path::Path,
    time::{SystemTime, UNIX_EPOCH},
};

use prost::Message;

use crate::files;

/// `tensorflow.Event`, reduced to what is written here.
#[derive(Clone, PartialEq, Message)]
pub struct Event {
    /// Seconds since the epoch.
    #[prost(double, tag = "1")]
    pub wall_time: f64,
    /// Global step (the training episode).
    #[prost(int64, tag = "2")]
    pub step: i64,
    /// `brain.Event:2` in the first event of a file.
    #[prost(string, optional, tag = "3")]
    pub file_version: Option<String>,
    /// Scalars of this step.
    #[prost(message, optional, tag = "5")]
    pub summary: Option<Summary>,
}

/// `tensorflow.Summary`.
#[derive(Clone, PartialEq, Message)]
pub struct Summary {
    /// One entry per scalar.
    #[prost(message, repeated, tag = "1")]
    pub value: Vec<SummaryValue>,
}

/// `tensorflow.Summary.Value` with a `simple_value`.
#[derive(Clone, PartialEq, Message)]
pub struct SummaryValue {
    /// Name of the series, e.g. `train/team_return`.
    #[prost(string, tag = "1")]
    pub tag: String,
    /// The value.
    #[prost(float, optional, tag = "2")]
    pub simple_value: Option<f32>,
}

fn masked_crc(data: &[u8]) -> u32 {
    let crc = crc32c::crc32c(data);
    crc.rotate_right(15).wrapping_add(0xa282_ead8)
}

/// Appends scalar summaries to one event file.
pub struct EventWriter {
    out: BufWriter<File>,
}

fn now() -> f64 {
    SystemTime::now().duration_since(UNIX_EPOCH).map(|d| d.as_secs_f64()).unwrap_or(0.0)
}

impl EventWriter {
    /// Creates `dir/events.out.tfevents.fireswarm` and writes its version record.
    pub fn create(dir: &Path) -> std::io::Result<Self> {
        Self::create_file(&dir.join(files::EVENTS))
    }

    fn create_file(path: &Path) -> std::io::Result<Self> {
        let file = File::create(path)?;
        let mut w = Self { out: BufWriter::new(file) };
        w.write(&Event {
            wall_time: now(),
            step: 0,
            file_version: Some("brain.Event:2".into()),
            summary: None,
        })?;
        Ok(w)
    }

    /// A new event file for a resumed run: `events.out.tfevents.fireswarm.K`, the first K not
    /// taken. A killed run may have left a half-written record at the end of the old file, so
    /// it is not appended to; TensorBoard reads the files in order and drops the steps that the
    /// resumed run writes again, as it does after any restart.
    pub fn create_next(dir: &Path) -> std::io::Result<Self> {
        let first = dir.join(files::EVENTS);
        if !first.exists() {
            return Self::create(dir);
        }
        let k = (1..).find(|k| !dir.join(format!("{}.{k}", files::EVENTS)).exists()).expect("a free name");
        Self::create_file(&dir.join(format!("{}.{k}", files::EVENTS)))
    }

    fn write(&mut self, event: &Event) -> std::io::Result<()> {
        let payload = event.encode_to_vec();
        let len = (payload.len() as u64).to_le_bytes();
        self.out.write_all(&len)?;
        self.out.write_all(&masked_crc(&len).to_le_bytes())?;
        self.out.write_all(&payload)?;
        self.out.write_all(&masked_crc(&payload).to_le_bytes())?;
        Ok(())
    }

    /// Writes the scalars `(tag, value)` of `step`; non-finite values are skipped.
    pub fn scalars(&mut self, step: i64, values: &[(&str, f64)]) -> std::io::Result<()> {
        let value = values
            .iter()
            .filter(|(_, v)| v.is_finite())
            .map(|(tag, v)| SummaryValue { tag: tag.to_string(), simple_value: Some(*v as f32) })
            .collect();
        self.write(&Event { wall_time: now(), step, file_version: None, summary: Some(Summary { value }) })
    }

    /// Flushes to disk.
    pub fn flush(&mut self) -> std::io::Result<()> {
        self.out.flush()
    }
}

/// Reads every event of a file, checking both CRCs of every record.
#[cfg(test)]
pub fn read_events(path: &Path) -> Result<Vec<Event>, String> {
    let bytes = std::fs::read(path).map_err(|e| e.to_string())?;
    let mut events = Vec::new();
    let mut at = 0;
    let word = |b: &[u8]| u32::from_le_bytes(b.try_into().expect("4 bytes"));
    while at < bytes.len() {
        let header = bytes.get(at..at + 12).ok_or("truncated record header")?;
        if word(&header[8..12]) != masked_crc(&header[..8]) {
            return Err(format!("bad length CRC at byte {at}"));
        }
        let len = u64::from_le_bytes(header[..8].try_into().expect("8 bytes")) as usize;
        let payload = bytes.get(at + 12..at + 12 + len).ok_or("truncated record")?;
        let crc = bytes.get(at + 12 + len..at + 16 + len).ok_or("truncated record CRC")?;
        if word(crc) != masked_crc(payload) {
            return Err(format!("bad payload CRC at byte {at}"));
        }
        events.push(Event::decode(payload).map_err(|e| e.to_string())?);
        at += 16 + len;
    }
    Ok(events)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn masked_crc_matches_tensorflow() {
        // CRC-32C of "123456789" is 0xe3069283 (RFC 3720); TensorFlow's mask rotates it right
        // by 15 bits and adds 0xa282ead8.
        assert_eq!(crc32c::crc32c(b"123456789"), 0xe306_9283);
        assert_eq!(masked_crc(b"123456789"), 0xe306_9283u32.rotate_right(15).wrapping_add(0xa282_ead8));
    }

    #[test]
    fn scalars_round_trip_through_the_framing() {
        let dir = tempfile::tempdir().unwrap();
        let mut w = EventWriter::create(dir.path()).unwrap();
        w.scalars(3, &[("train/team_return", -12.5), ("train/critic_loss", f64::NAN)]).unwrap();
        w.flush().unwrap();
        let events = read_events(&dir.path().join("events.out.tfevents.fireswarm")).unwrap();
        assert_eq!(events.len(), 2);
        assert_eq!(events[0].file_version.as_deref(), Some("brain.Event:2"));
        let s = events[1].summary.as_ref().unwrap();
        assert_eq!(events[1].step, 3);
        assert_eq!(s.value.len(), 1, "the NaN is skipped");
        assert_eq!((s.value[0].tag.as_str(), s.value[0].simple_value), ("train/team_return", Some(-12.5)));
    }
}
