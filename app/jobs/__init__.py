"""Jobs: their lifecycle (a pure state machine) and their durable store."""
