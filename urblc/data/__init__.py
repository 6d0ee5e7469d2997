"""Data shipped with urblc: thruster parameter presets and the T200 bollard data they fit."""
