"""campaign (under construction in this session)."""
