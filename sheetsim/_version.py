"""The release number: one place, read by the face, the report and the study files."""
__version__ = "0.1.0"
