"""The scenarios shipped with eventswarm, as package data (read with :mod:`eventswarm.config.catalog`)."""
