"""decision (under construction in this session)."""
