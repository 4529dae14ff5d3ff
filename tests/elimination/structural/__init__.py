"""Tests of rpinn.elimination.structural."""
