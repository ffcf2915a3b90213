"""Export glTF: the driven garment, its motion and its database for engines and the web."""
