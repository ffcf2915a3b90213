"""Fitting the database to its own examples: thresholds, powers and regions by leave-one-out."""
