"""MLflow helpers shared by every stage."""
