"""Studies built on the engine. Nothing in the library imports them."""
