"""app: the web service, storage, job runner, 3D replay and the ``weed`` command line."""
