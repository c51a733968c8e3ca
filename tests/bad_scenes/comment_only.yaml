# Only a comment, no keys: an empty scene; the error must say the scene is empty / name a missing key.
