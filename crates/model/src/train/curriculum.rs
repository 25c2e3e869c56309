//! The loss curriculum: reconstruction only at first, the separation and length
//! constraints from epoch `e` on (L = L_recon + 1[epoch >= e] (w_r L_length + w_s L_sep)).

/// When the constraint losses switch on.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Curriculum {
    /// Epochs (fractional) of reconstruction-only training.
    pub constraints_after_epochs: f64,
}

impl Curriculum {
    /// Whether the constraints apply at (fractional) epoch `epoch`.
    pub fn constraints_on(&self, epoch: f64) -> bool {
        epoch >= self.constraints_after_epochs
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn constraints_start_at_the_configured_epoch() {
        let c = Curriculum {
            constraints_after_epochs: 2.0,
        };
        assert!(!c.constraints_on(0.0));
        assert!(!c.constraints_on(1.999));
        assert!(c.constraints_on(2.0));
        let always = Curriculum {
            constraints_after_epochs: 0.0,
        };
        assert!(always.constraints_on(0.0));
    }
}
