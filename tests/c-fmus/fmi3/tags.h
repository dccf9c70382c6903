/* exocosim test FMUs (FMI 3.0): variable type tags used in a model's var_types[]. */
#ifndef EXO_TAGS_H
#define EXO_TAGS_H
enum {
    T_FLOAT32, T_FLOAT64, T_INT8, T_UINT8, T_INT16, T_UINT16, T_INT32, T_UINT32,
    T_INT64, T_UINT64, T_BOOLEAN, T_STRING, T_BINARY, T_ENUM
};
#endif
