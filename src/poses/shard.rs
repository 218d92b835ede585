//! Shards: a pose source cut into N contiguous, near-equal ranges, so that the tasks of a
//! cluster's job array run one each (`musclewrap sweep --shard I/N`) and `musclewrap merge`
//! puts their outputs back together. Which poses a shard holds depends on the source alone:
//! shard I of N over T poses is poses ⌊I·T/N⌋ up to (not including) ⌊(I+1)·T/N⌋, whatever
//! machine, device or chunk size runs it; the poses keep their numbers in the whole source.

use std::io::Read;
use std::ops::Range;
use std::path::Path;

use super::{PoseSource, RowReader};
use crate::error::{Error, Result};
use crate::model::{GridAxis, Model};
use crate::numeric::Fnv1a;

/// Shard `index` (from 0, as Slurm's `$SLURM_ARRAY_TASK_ID` counts) of `count`.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Shard {
    /// Which shard, from 0.
    pub index: usize,
    /// How many shards the source is cut into.
    pub count: usize,
}

impl Shard {
    /// Reads `I/N`, as `--shard` takes it.
    pub fn parse(text: &str) -> Result<Shard> {
        let bad = |why: String| Error::invalid("--shard", text, why);
        let (i, n) = text
            .split_once('/')
            .ok_or_else(|| bad("expected I/N: shard I (counting from 0, as $SLURM_ARRAY_TASK_ID does) of N".into()))?;
        let whole = |s: &str, what: &str| {
            s.trim().parse::<usize>().map_err(|_| bad(format!("{what} \"{s}\" is not a whole number")))
        };
        let (index, count) = (whole(i, "I")?, whole(n, "N")?);
        if count == 0 {
            return Err(bad("N is 0: there is at least one shard".into()));
        }
        if index >= count {
            return Err(bad(format!(
                "I is {index}: shards count from 0, so I/{count} goes from 0/{count} to {}/{count}",
                count - 1
            )));
        }
        Ok(Shard { index, count })
    }

    /// The poses of this shard among `total`: ⌊I·T/N⌋..⌊(I+1)·T/N⌋. The shards of one count
    /// cover 0..T once each, in order, their sizes differing by at most one.
    pub fn range(&self, total: usize) -> Range<usize> {
        let at = |k: usize| (k as u128 * total as u128 / self.count as u128) as usize;
        at(self.index)..at(self.index + 1)
    }
}

impl std::fmt::Display for Shard {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{}/{}", self.index, self.count)
    }
}

impl PoseSource {
    /// The poses of `range` alone (a shard's), each keeping its number in the whole source: a
    /// grid starts at pose `range.start`; a file's rows before it are read and passed by.
    pub fn window(self, range: Range<usize>) -> PoseSource {
        match self {
            PoseSource::Grid(mut g) => {
                g.next = range.start.min(g.total);
                g.total = range.end.clamp(g.next, g.total);
                PoseSource::Grid(g)
            }
            PoseSource::Rows(inner) => PoseSource::Rows(Box::new(Window {
                inner,
                skip: range.start,
                left: range.end.saturating_sub(range.start),
            })),
        }
    }
}

/// A file's rows from `skip` on, `left` of them at most.
struct Window {
    inner: Box<dyn RowReader>,
    skip: usize,
    left: usize,
}

impl RowReader for Window {
    fn read(&mut self, max: usize, out: &mut Vec<f64>) -> Result<usize> {
        let mut passed = Vec::new();
        while self.skip > 0 {
            passed.clear();
            let got = self.inner.read(self.skip.min(4096), &mut passed)?;
            if got == 0 {
                // The file ended before the window: it holds no poses.
                self.left = 0;
                break;
            }
            self.skip -= got;
        }
        let got = self.inner.read(max.min(self.left), out)?;
        self.left -= got;
        Ok(got)
    }

    fn len_hint(&self) -> Option<usize> {
        Some(self.left)
    }
}

/// A fingerprint of a pose file's bytes, so that `merge` can tell whether shards read the
/// same file.
pub fn file_fingerprint(path: &Path) -> Result<String> {
    let io = |source| Error::Io { path: path.display().to_string(), source };
    let mut file = std::fs::File::open(path).map_err(io)?;
    let (mut h, mut buffer) = (Fnv1a::default(), vec![0u8; 1 << 16]);
    loop {
        let n = file.read(&mut buffer).map_err(io)?;
        if n == 0 {
            return Ok(h.hex());
        }
        h.add(&buffer[..n]);
    }
}

/// A fingerprint of a grid: each axis' coordinate and every one of its values, exactly.
pub fn grid_fingerprint(model: &Model, axes: &[GridAxis]) -> String {
    let mut h = Fnv1a::default();
    for a in axes {
        h.add(model.coordinates[a.coordinate].name.as_bytes());
        h.add(&(a.len() as u64).to_le_bytes());
        for k in 0..a.len() {
            h.add(&a.value(k).to_le_bytes());
        }
    }
    h.hex()
}

#[cfg(test)]
mod tests {
    use super::*;

    /// For every count of poses and shards, the shards cover the poses once each, in order,
    /// near-equal (sizes differing by at most one), empty only when there are fewer poses
    /// than shards.
    #[test]
    fn shards_cover_the_poses_once_in_near_equal_ranges() {
        for total in [0, 1, 2, 5, 7, 100, 2301, 1_000_003] {
            for count in [1, 2, 3, 4, 7, 16, 1000] {
                let ranges: Vec<Range<usize>> = (0..count).map(|index| Shard { index, count }.range(total)).collect();
                assert_eq!(ranges[0].start, 0);
                assert_eq!(ranges[count - 1].end, total);
                for w in ranges.windows(2) {
                    assert_eq!(w[0].end, w[1].start, "{total} poses, {count} shards");
                }
                let sizes: Vec<usize> = ranges.iter().map(|r| r.len()).collect();
                let (lo, hi) = (sizes.iter().min().unwrap(), sizes.iter().max().unwrap());
                assert!(hi - lo <= 1, "{total} poses, {count} shards: {sizes:?}");
                assert_eq!(*lo == 0, total < count, "{total} poses, {count} shards");
            }
        }
        // No overflow where I·T passes 2^64.
        let r = Shard { index: 999_999, count: 1_000_000 }.range(usize::MAX);
        assert_eq!(r.end, usize::MAX);
    }

    /// `--shard` takes I/N with 0 <= I < N, and each refusal names the flag and the value.
    #[test]
    fn shard_is_read_as_i_of_n() {
        assert_eq!(Shard::parse("2/3").unwrap(), Shard { index: 2, count: 3 });
        assert_eq!(Shard::parse(" 0 / 1 ").unwrap(), Shard { index: 0, count: 1 });
        for (text, why) in
            [("3/3", "from 0/3 to 2/3"), ("1/0", "N is 0"), ("a/3", "\"a\""), ("3", "expected I/N"), ("-1/3", "\"-1\"")]
        {
            let e = Shard::parse(text).unwrap_err().to_string();
            assert!(e.contains("--shard") && e.contains(text.trim()) && e.contains(why), "{text}: {e}");
        }
    }

    /// A grid's and a file's window give the whole source's poses of the range, numbers kept.
    #[test]
    fn a_window_gives_the_range_of_the_whole() {
        let model = crate::model::file::k2_shoulder().unwrap();
        let n = model.coordinates.len();
        let read_all = |mut s: PoseSource| {
            let mut out = Vec::new();
            while s.next_chunk(n, 3, &mut out).unwrap() > 0 {}
            out
        };
        let grid = || PoseSource::Grid(super::super::Grid::new(&model, model.sweep.clone()));
        let whole = read_all(grid());
        let total = whole.len() / n;
        let shard = Shard { index: 1, count: 3 }.range(total);
        let part = grid().window(shard.clone());
        assert_eq!(part.len_hint(), Some(shard.len()));
        assert_eq!(read_all(part), whole[shard.start * n..shard.end * n]);
        let values: Vec<f64> = (0..7 * 2).map(|v| v as f64).collect();
        let rows = || super::super::ArrayRows::new(&model, vec![0, 1], values.clone(), 7, true).unwrap();
        let whole = read_all(PoseSource::Rows(Box::new(rows())));
        let part = PoseSource::Rows(Box::new(rows())).window(2..5);
        assert_eq!(part.len_hint(), Some(3));
        assert_eq!(read_all(part), whole[2 * n..5 * n]);
        assert!(read_all(PoseSource::Rows(Box::new(rows())).window(7..7)).is_empty());
    }
}
