"""Formulations: bodies + force elements + a task -> equations to integrate."""
