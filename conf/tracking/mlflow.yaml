# MLflow tracking: SQLite store in the project root unless MLFLOW_TRACKING_URI is set.
enabled: true
tracking_uri: ${oc.env:MLFLOW_TRACKING_URI,null}   # null -> sqlite:///<root>/mlflow.db
experiment: default   # each stage config sets its own (one experiment per stage)
