"""Estimation: the adaptive laws' parameter estimators and the joint observer."""
