//! Input and output for cascade-ahrs: recordings, user logs, estimates.
//!
//! * **Recordings** in the layout of `shared/data/README.md` ([`Recording`], [`ImuReader`],
//!   [`GnssReader`], [`TruthReader`], [`Meta`]): a folder with `imu.csv`, optional `gnss.csv`,
//!   `truth.csv` (each plain or `.csv.gz`, the plain one preferred) and `meta.json`. Readers
//!   stream with bounded memory and find columns by header name; the columns a reader does
//!   not use are skipped, not parsed (`ImuReader::without_mag`, `TruthReader::without_euler`
//!   for callers that need neither), and `TaggedRows::rows_hint` estimates a plain file's
//!   rows to reserve memory for them.
//! * **User logs** through a TOML description ([`LogLayout`]): delimiter, header, columns by name
//!   or index, units, accelerometer sign, mount rotation; output in SI units, FRD body frame.
//! * **Time faults** ([`TimeCheck`], [`TimeFault`], [`ReadReport`]): every parsed row is passed
//!   through; gaps, repeated, backwards and duplicate stamps are tagged and counted, never
//!   silently dropped.
//! * **Logs from real systems**: PX4 ULog ([`read_ulog`]), u-blox UBX ([`read_ubx`]: NAV-PVT
//!   velocity, NAV-ATT / HNR-ATT attitude, and the ESF-RAW / ESF-MEAS IMU samples of
//!   dead-reckoning modules on a clock fitted to GPS time), NMEA 0183 ([`read_nmea`]); errors
//!   name the byte offset (binary) or line.
//! * **Writers** for the recording files ([`ImuWriter`], [`GnssWriter`], [`TruthWriter`]) and the
//!   estimate CSV ([`EstimateWriter`], read back by [`EstimateReader`]); `.gz` paths are
//!   compressed.
//!
//! # Frames and units
//!
//! Navigation frame NED, body frame FRD. The accelerometer is **specific force**: a level unit at
//! rest reads `[0, 0, -g]` in FRD. Recording files keep their own sensor frame (BROAD is z up;
//! see [`Meta::sensor_frame`]); user logs are rotated into FRD by their layout's `[mount]`.
//!
//! # Errors
//!
//! Every malformed input gives an [`IoError`] naming the file, the 1-based line and the 1-based
//! column (field number for CSV) and what was expected, e.g.
//! `imu.csv:17:4 (column gyr_z): expected a number, found "abc"`. Nothing panics on any input.
//! NaN and infinity literals are numbers: they are passed on and counted in
//! [`ReadReport::non_finite`].
//!
//! # Example
//!
//! ```no_run
//! use cascade_ahrs_io::{Recording, TaggedRows};
//! # fn main() -> Result<(), cascade_ahrs_io::IoError> {
//! let rec = Recording::open("shared/data/gis-drive-seed1")?;
//! let mut imu = rec.imu()?.with_faults();
//! for row in &mut imu {
//!     let (row, fault) = row?;
//!     if fault.is_non_increasing() {
//!         continue;
//!     }
//!     let _ = (row.t_s, row.gyr_rad_s, row.acc_m_s2);
//! }
//! println!("{}", imu.report());
//! # Ok(())
//! # }
//! ```

#![warn(missing_docs)]

mod error;
mod estimate;
mod layout;
mod nmea;
mod recording;
mod rows;
mod table;
mod time;
mod ubx;
mod ulog;
mod write;

pub use error::{IoError, Result};
pub use estimate::{EstimateReader, EstimateRow, EstimateWriter, ESTIMATE_HEADER};
pub use layout::{
    AccelSign, AccelSpec, AccelUnit, ColumnRef, CommentChar, Delimiter, GnssSpec, GyroSpec,
    GyroUnit, LayoutGnssReader, LayoutImuReader, LogLayout, MagSpec, Mount, TimeSpec, TimeUnit,
    UserLog, VelFrame, STANDARD_GRAVITY_M_S2,
};
pub use nmea::{read_nmea, NmeaData, NmeaFix};
pub use recording::{
    find_recordings, GnssReader, ImuReader, Meta, Recording, RecordingData, TaggedRows,
    TruthReader, WithFaults,
};
pub use rows::{GnssRow, ImuRow, TruthRow};
pub use time::{ReadOptions, ReadReport, TimeCheck, TimeFault};
pub use ubx::{read_ubx, EsfMessage, EsfSample, SensorClock, UbxData};
pub use ulog::{read_ulog, Dropout, GnssFix, ImuTopic, UlogData, UlogOptions};
pub use write::{
    format_g, push_g, GnssWriter, ImuWriter, TruthColumns, TruthWriter, TIME_DIGITS, VALUE_DIGITS,
};
