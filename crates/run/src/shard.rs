//! A task of a cluster array job: shard I of N of a command's work, named by `--shard I/N`
//! or read from the Slurm array task's variables.

use std::str::FromStr;

/// Task `index` of `count` (0-based, as Slurm numbers an array `--array=0-(N-1)`).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Shard {
    /// This task, in `0..count`.
    pub index: usize,
    /// Tasks in all.
    pub count: usize,
}

impl FromStr for Shard {
    type Err = String;

    /// `I/N` with 0 <= I < N.
    fn from_str(text: &str) -> Result<Shard, String> {
        let bad = || format!("'{text}' is not a shard I/N with 0 <= I < N (for example 0/4)");
        let (index, count) = text.split_once('/').ok_or_else(bad)?;
        let index: usize = index.trim().parse().map_err(|_| bad())?;
        let count: usize = count.trim().parse().map_err(|_| bad())?;
        (index < count)
            .then_some(Shard { index, count })
            .ok_or_else(bad)
    }
}

impl Shard {
    /// Whether item `number` of the work (chunks, sessions, ..., numbered from 0) is this
    /// shard's: one in every `count`, from `index` (round robin).
    pub fn owns(&self, number: usize) -> bool {
        number % self.count == self.index
    }

    /// The shard of a Slurm array task, from `SLURM_ARRAY_TASK_ID`, `SLURM_ARRAY_TASK_COUNT`
    /// and `SLURM_ARRAY_TASK_MIN` as `variable` reads them (an array `--array=1-4` is shards
    /// 0/4 .. 3/4); `None` outside an array job, an error for values that do not make a shard.
    pub fn from_slurm(variable: impl Fn(&str) -> Option<String>) -> Option<Result<Shard, String>> {
        let id = variable("SLURM_ARRAY_TASK_ID")?;
        let number = |name: &str, text: Option<String>| -> Result<usize, String> {
            let text =
                text.ok_or_else(|| format!("{name} is not set beside SLURM_ARRAY_TASK_ID"))?;
            text.trim()
                .parse()
                .map_err(|_| format!("{name} is '{text}', not a number"))
        };
        let shard = (|| {
            let id = number("SLURM_ARRAY_TASK_ID", Some(id))?;
            let count = number("SLURM_ARRAY_TASK_COUNT", variable("SLURM_ARRAY_TASK_COUNT"))?;
            let min = match variable("SLURM_ARRAY_TASK_MIN") {
                Some(text) => number("SLURM_ARRAY_TASK_MIN", Some(text))?,
                None => 0,
            };
            let index = id.checked_sub(min).filter(|&i| i < count).ok_or_else(|| {
                format!(
                    "SLURM_ARRAY_TASK_ID {id} is not one of {count} tasks from \
                     SLURM_ARRAY_TASK_MIN {min} (an array with a step is not supported)"
                )
            })?;
            Ok(Shard { index, count })
        })();
        Some(shard)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn shards_parse_as_i_of_n() {
        assert_eq!("2/4".parse(), Ok(Shard { index: 2, count: 4 }));
        let shard = Shard { index: 2, count: 4 };
        let owned: Vec<usize> = (0..11).filter(|&n| shard.owns(n)).collect();
        assert_eq!(owned, vec![2, 6, 10]);
        for bad in ["4/4", "1", "a/2", "0/0", "-1/3"] {
            assert!(bad.parse::<Shard>().is_err(), "{bad}");
        }
    }

    #[test]
    fn slurm_arrays_number_shards_from_their_first_task() {
        let env = |vars: &'static [(&'static str, &'static str)]| {
            move |name: &str| {
                vars.iter()
                    .find(|(k, _)| *k == name)
                    .map(|(_, v)| v.to_string())
            }
        };
        assert_eq!(Shard::from_slurm(env(&[])), None);
        let zero_based: &[(&str, &str)] = &[
            ("SLURM_ARRAY_TASK_ID", "3"),
            ("SLURM_ARRAY_TASK_COUNT", "4"),
        ];
        assert_eq!(
            Shard::from_slurm(env(zero_based)),
            Some(Ok(Shard { index: 3, count: 4 }))
        );
        let one_based: &[(&str, &str)] = &[
            ("SLURM_ARRAY_TASK_ID", "1"),
            ("SLURM_ARRAY_TASK_COUNT", "4"),
            ("SLURM_ARRAY_TASK_MIN", "1"),
        ];
        assert_eq!(
            Shard::from_slurm(env(one_based)),
            Some(Ok(Shard { index: 0, count: 4 }))
        );
        let stepped: &[(&str, &str)] = &[
            ("SLURM_ARRAY_TASK_ID", "8"),
            ("SLURM_ARRAY_TASK_COUNT", "4"),
            ("SLURM_ARRAY_TASK_MIN", "0"),
        ];
        assert!(Shard::from_slurm(env(stepped)).unwrap().is_err());
        let no_count: &[(&str, &str)] = &[("SLURM_ARRAY_TASK_ID", "0")];
        assert!(Shard::from_slurm(env(no_count)).unwrap().is_err());
    }
}
