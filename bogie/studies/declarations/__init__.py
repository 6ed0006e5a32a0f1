"""The built-in studies' declarations, one module each (``bogie.studies.registry``)."""
