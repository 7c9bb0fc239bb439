//! Evaluation tools for real user studies: path and acceleration metrics, the Wilcoxon
//! signed-rank test and SUS scoring.
