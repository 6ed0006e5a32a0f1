"""HTTP routers, one per resource; they call services, never the science directly."""
