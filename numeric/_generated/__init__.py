"""Committed generated assembly modules (see symbolic.codegen). Do not edit."""
