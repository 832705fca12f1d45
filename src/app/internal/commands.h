// The hitf subcommands, one function each (argv[first] is the first option after the name).
#pragma once

namespace hitf::app {

int RenderCommand(int argc, char** argv, int first);
int ObjectsCommand(int argc, char** argv, int first);
int ScenesCommand(int argc, char** argv, int first);
int DbCommand(int argc, char** argv, int first);
int PlaceCommand(int argc, char** argv, int first);
int AblationCommand(int argc, char** argv, int first);
int MergeCommand(int argc, char** argv, int first);
int CompareCommand(int argc, char** argv, int first);
int TextBenchCommand(int argc, char** argv, int first);
int DatasetCommand(int argc, char** argv, int first);
int PerceiveCommand(int argc, char** argv, int first);
int PerceptionEvalCommand(int argc, char** argv, int first);
int FaceDatasetCommand(int argc, char** argv, int first);
int IdentityEvalCommand(int argc, char** argv, int first);
int EnrollCommand(int argc, char** argv, int first);
int PickPlaceCommand(int argc, char** argv, int first);
int CalibrateCommand(int argc, char** argv, int first);
int ArmEvalCommand(int argc, char** argv, int first);

}  // namespace hitf::app
