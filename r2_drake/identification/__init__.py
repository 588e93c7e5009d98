"""`r2-sim identify`: a series-elastic drive's figures from its own sensed signals."""
