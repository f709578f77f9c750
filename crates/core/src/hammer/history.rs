//! The hammer crack's history in a few numbers: initiation, average speed, bursts.

/// Headline numbers of a hammer run's crack history.
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct CrackHistory {
    /// Time of the first break at the notch, s.
    pub initiation_s: Option<f64>,
    /// (last length − first length)/(last time − first time), m/s.
    pub average_speed_m_s: Option<f64>,
    /// Mean least-squares speed within bursts (runs of ≥ 3 tip advances without a pause), m/s.
    pub burst_speed_m_s: Option<f64>,
    /// Bursts found.
    pub bursts: usize,
    /// End of the first burst after initiation: the first departure from the initial speed, s.
    pub first_departure_after_initiation_s: Option<f64>,
    /// A gap between tip advances longer than this is a pause, s.
    pub pause_s: f64,
}

/// Summarise tip events: a pause is a gap longer than the time a crack at 0.1·c2 needs to
/// advance one spacing.
pub fn crack_history(t: &[f64], len: &[f64], spacing_m: f64, c2_m_s: f64) -> CrackHistory {
    let pause = spacing_m / (0.1 * c2_m_s);
    let n = t.len();
    let mut bursts: Vec<(usize, usize)> = Vec::new();
    let mut start = 0;
    for k in 1..=n {
        if k == n || t[k] - t[k - 1] > pause {
            if k - start >= 3 {
                bursts.push((start, k));
            }
            start = k;
        }
    }
    let mut wsum = 0.0;
    let mut vsum = 0.0;
    for &(a, b) in &bursts {
        if let Some(f) = crate::crack::fit_velocity(&t[a..b], &len[a..b], f64::NEG_INFINITY, f64::INFINITY) {
            vsum += f.v_m_s * (b - a) as f64;
            wsum += (b - a) as f64;
        }
    }
    CrackHistory {
        initiation_s: t.first().copied(),
        average_speed_m_s: (n >= 2 && t[n - 1] > t[0]).then(|| (len[n - 1] - len[0]) / (t[n - 1] - t[0])),
        burst_speed_m_s: (wsum > 0.0).then(|| vsum / wsum),
        bursts: bursts.len(),
        first_departure_after_initiation_s: bursts.first().map(|&(_, b)| t[b - 1] - t[0]),
        pause_s: pause,
    }
}
