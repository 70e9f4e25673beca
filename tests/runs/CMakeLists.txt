sinscal_add_test_folder(runs LIBS sinscal_runs)
