"""Serial protocol, Arduino firmware, virtual Arduino and bridge node."""
