"""One module per pipeline stage; each owns its programs' inputs, its textures and a release()."""
