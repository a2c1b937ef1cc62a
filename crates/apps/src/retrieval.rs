//! Retrieval scores of a dissimilarity matrix against class labels: each
//! shape is a query, the others are ranked by increasing dissimilarity,
//! and the shapes of the query's class are the relevant ones.
//!
//! Ties are broken by index (the lower index ranks first), so every score
//! is deterministic.

use faer::Mat;

use crate::error::AppsError;

/// The class label of a shape named by TOSCA's convention: the name
/// without its trailing digits and underscores (`david10` → `david`,
/// `8_man_01` → `8_man`).
pub fn class_label(name: &str) -> String {
    name.trim_end_matches(|c: char| c.is_ascii_digit() || c == '_')
        .to_string()
}

/// Scores of [`retrieval`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Retrieval {
    /// The fraction of the queries whose first-ranked shape has their
    /// class (queries alone in their class, which cannot hit, left out as
    /// in the mean average precision).
    pub nearest_neighbor_accuracy: f64,
    /// Mean over the queries with at least one relevant shape of the
    /// average precision $\frac1R\sum_{r=1}^{R} \frac{r}{k_r}$, where $R$ is
    /// the number of relevant shapes and $k_r$ the rank (1-based) of the
    /// $r$-th of them: 1 exactly when every query ranks its whole class first.
    pub mean_average_precision: f64,
    /// Queries scored: those with at least one other shape of their class.
    pub queries: usize,
}

/// Nearest-neighbour accuracy and mean average precision of `d` (an
/// $N\times N$ dissimilarity, diagonal ignored) for labels `classes`.
///
/// # Errors
/// [`AppsError::InvalidParameter`] when `d` is not $N\times N$ for $N$
/// labels, $N < 2$, an entry off the diagonal is not finite, or no class
/// has two members.
pub fn retrieval<T: PartialEq>(d: &Mat<f64>, classes: &[T]) -> Result<Retrieval, AppsError> {
    check(d, classes.len())?;
    let n = classes.len();
    let (mut hits, mut ap_sum, mut queries) = (0usize, 0.0, 0usize);
    for q in 0..n {
        let ranking = ranking(d, q);
        let relevant = ranking
            .iter()
            .filter(|&&j| classes[j] == classes[q])
            .count();
        if relevant == 0 {
            continue;
        }
        if ranking.first().is_some_and(|&j| classes[j] == classes[q]) {
            hits += 1;
        }
        let mut found = 0usize;
        let mut precision_sum = 0.0;
        for (rank, &j) in ranking.iter().enumerate() {
            if classes[j] == classes[q] {
                found += 1;
                precision_sum += found as f64 / (rank + 1) as f64;
            }
        }
        ap_sum += precision_sum / relevant as f64;
        queries += 1;
    }
    if queries == 0 {
        return Err(AppsError::InvalidParameter {
            name: "classes",
            reason: "no class has two members: nothing is relevant to any query".into(),
        });
    }
    Ok(Retrieval {
        nearest_neighbor_accuracy: hits as f64 / queries as f64,
        mean_average_precision: ap_sum / queries as f64,
        queries,
    })
}

/// The other shapes ranked for query `q`: increasing dissimilarity, ties by index.
fn ranking(d: &Mat<f64>, q: usize) -> Vec<usize> {
    let mut others: Vec<usize> = (0..d.nrows()).filter(|&j| j != q).collect();
    others.sort_by(|&a, &b| d[(q, a)].total_cmp(&d[(q, b)]).then(a.cmp(&b)));
    others
}

fn check(d: &Mat<f64>, n: usize) -> Result<(), AppsError> {
    if d.nrows() != n || d.ncols() != n || n < 2 {
        return Err(AppsError::InvalidParameter {
            name: "dissimilarity",
            reason: format!(
                "{}×{} matrix for {n} labels (square, one row per label, at least 2)",
                d.nrows(),
                d.ncols()
            ),
        });
    }
    for i in 0..n {
        for j in 0..n {
            if i != j && !d[(i, j)].is_finite() {
                return Err(AppsError::InvalidParameter {
                    name: "dissimilarity",
                    reason: format!("entry ({i}, {j}) is {}", d[(i, j)]),
                });
            }
        }
    }
    Ok(())
}

/// Mean dissimilarities of [`group_separation`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GroupSeparation {
    /// Mean over the pairs of different classes in the same group.
    pub within: f64,
    /// Mean over the pairs in different groups.
    pub between: f64,
    /// Pairs in `within`.
    pub within_pairs: usize,
    /// Pairs in `between`.
    pub between_pairs: usize,
}

impl GroupSeparation {
    /// Whether the groups separate: `within < between`.
    pub fn separated(&self) -> bool {
        self.within < self.between
    }
}

/// How well super-classes (`groups[i]`: the group of shape `i`, `None`
/// to leave it out) separate beyond the classes: the mean dissimilarity of
/// the pairs of *different* classes in one group against that of the pairs
/// in different groups (pairs of one class are left out, so class blocks
/// alone do not make groups look separated).
///
/// # Errors
/// [`AppsError::InvalidParameter`] as [`retrieval`], when `groups` has
/// another length, or when either kind of pair is absent.
pub fn group_separation<T: PartialEq>(
    d: &Mat<f64>,
    classes: &[T],
    groups: &[Option<usize>],
) -> Result<GroupSeparation, AppsError> {
    check(d, classes.len())?;
    if groups.len() != classes.len() {
        return Err(AppsError::InvalidParameter {
            name: "groups",
            reason: format!("{} groups for {} shapes", groups.len(), classes.len()),
        });
    }
    let (mut within, mut between) = (Vec::new(), Vec::new());
    for i in 0..classes.len() {
        for j in i + 1..classes.len() {
            match (groups[i], groups[j]) {
                (Some(a), Some(b)) if a == b && classes[i] != classes[j] => within.push(d[(i, j)]),
                (Some(a), Some(b)) if a != b => between.push(d[(i, j)]),
                _ => {}
            }
        }
    }
    if within.is_empty() || between.is_empty() {
        return Err(AppsError::InvalidParameter {
            name: "groups",
            reason: format!(
                "{} pairs of different classes in one group, {} pairs across groups: both must be present",
                within.len(),
                between.len()
            ),
        });
    }
    let mean = |v: &[f64]| v.iter().sum::<f64>() / v.len() as f64;
    Ok(GroupSeparation {
        within: mean(&within),
        between: mean(&between),
        within_pairs: within.len(),
        between_pairs: between.len(),
    })
}

#[cfg(test)]
mod tests {
    #![allow(clippy::unwrap_used)]
    use super::*;

    #[test]
    fn class_labels_drop_the_trailing_number() {
        assert_eq!(class_label("david10"), "david");
        assert_eq!(class_label("8_man_01"), "8_man");
        assert_eq!(class_label("cat"), "cat");
    }

    fn matrix(rows: &[&[f64]]) -> Mat<f64> {
        Mat::from_fn(rows.len(), rows.len(), |i, j| rows[i][j])
    }

    /// Two classes, each ranked first by its members: NN 1, mAP 1.
    #[test]
    fn perfect_ranking_scores_one() {
        let d = matrix(&[
            &[0.0, 1.0, 5.0, 6.0],
            &[1.0, 0.0, 5.0, 6.0],
            &[5.0, 5.0, 0.0, 1.0],
            &[6.0, 6.0, 1.0, 0.0],
        ]);
        let r = retrieval(&d, &["a", "a", "b", "b"]).unwrap();
        assert_eq!(r.nearest_neighbor_accuracy, 1.0);
        assert_eq!(r.mean_average_precision, 1.0);
        assert_eq!(r.queries, 4);
    }

    /// Three shapes of class a and one of b, by hand. Query 0 ranks
    /// (3 b, 1 a, 2 a): AP = (1/2 + 2/3)/2 = 7/12, NN miss. Query 1 ranks
    /// (0 a, 2 a, 3 b): AP 1. Query 2 ranks (1 a, 3 b, 0 a): AP = (1 + 2/3)/2
    /// = 5/6. Query 3 has no relevant shape and is not scored. NN = 2/3,
    /// mAP = (7/12 + 1 + 5/6)/3 = 29/36.
    #[test]
    fn hand_computed_example() {
        let d = matrix(&[
            &[0.0, 2.0, 3.0, 1.0],
            &[2.0, 0.0, 2.5, 4.0],
            &[3.0, 1.0, 0.0, 2.0],
            &[1.0, 4.0, 2.0, 0.0],
        ]);
        // (not symmetric at (1, 2): row q is what ranks for query q)
        let r = retrieval(&d, &["a", "a", "a", "b"]).unwrap();
        assert_eq!(r.nearest_neighbor_accuracy, 2.0 / 3.0);
        assert!((r.mean_average_precision - 29.0 / 36.0).abs() < 1e-15);
        assert_eq!(r.queries, 3);
    }

    /// Equal dissimilarities rank by index.
    #[test]
    fn ties_break_by_index() {
        let d = matrix(&[&[0.0, 1.0, 1.0], &[1.0, 0.0, 1.0], &[1.0, 1.0, 0.0]]);
        let r = retrieval(&d, &["a", "b", "a"]).unwrap();
        // query 0 ranks (1 b, 2 a): AP 1/2, NN miss; query 2 ranks (0 a, 1 b):
        // AP 1, NN hit; query 1 is alone in class b
        assert_eq!(r.nearest_neighbor_accuracy, 0.5);
        assert_eq!(r.mean_average_precision, 0.75);
    }

    #[test]
    fn rejects_bad_inputs() {
        let d = matrix(&[&[0.0, 1.0], &[1.0, 0.0]]);
        assert!(retrieval(&d, &["a", "b"]).is_err());
        assert!(retrieval(&d, &["a"]).is_err());
        let mut nan = d.clone();
        nan[(0, 1)] = f64::NAN;
        assert!(retrieval(&nan, &["a", "a"]).is_err());
    }

    /// Classes a, b in group 0 and c in group 1; pairs of one class and
    /// shapes without a group are left out.
    #[test]
    fn group_means_by_hand() {
        let d = matrix(&[
            &[0.0, 0.1, 1.0, 3.0, 9.0],
            &[0.1, 0.0, 2.0, 5.0, 9.0],
            &[1.0, 2.0, 0.0, 7.0, 9.0],
            &[3.0, 5.0, 7.0, 0.0, 9.0],
            &[9.0, 9.0, 9.0, 9.0, 0.0],
        ]);
        let classes = ["a", "a", "b", "c", "d"];
        let groups = [Some(0), Some(0), Some(0), Some(1), None];
        let g = group_separation(&d, &classes, &groups).unwrap();
        assert_eq!((g.within_pairs, g.between_pairs), (2, 3));
        assert_eq!(g.within, 1.5);
        assert_eq!(g.between, 5.0);
        assert!(g.separated());
        assert!(group_separation(&d, &classes, &[Some(0); 5]).is_err());
    }
}
