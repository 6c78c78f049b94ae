"""Built-in display profiles (TOML), loadable by name: hrtgl.load_display('seed-8k')."""
